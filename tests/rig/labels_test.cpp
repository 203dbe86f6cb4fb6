#include "rig/labels.hpp"
#include "rig/rig.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

namespace vkface::rig {
namespace {

std::string errorOf(std::string_view csv) {
    const Result<LabelTable> r = parseLabels(csv, "labels.csv");
    return r.ok() ? std::string("(parsed)") : r.error().message;
}

TEST(LabelTable, ReadsAnySubsetInAnyOrderAndWritesRigOrder) {
    const Result<LabelTable> t = parseLabels("frame,time,visemeAA,jawOpen,neutral\n"
                                             "0, 0.0 ,0.5,0.25,1\n"
                                             "1,0.0333333,1,0.75,0\r\n"
                                             "\n",
                                             "labels.csv");
    ASSERT_TRUE(t.ok()) << t.error().message;
    ASSERT_EQ(t->rows(), 2u);
    ASSERT_EQ(t->shapes.size(), 2u);
    EXPECT_EQ(t->shapes[0], *indexOf("jawOpen")); // jawOpen comes first in the rig
    EXPECT_EQ(t->shapes[1], *indexOf("visemeAA"));
    EXPECT_FLOAT_EQ(t->weight(0, 0), 0.25f);
    EXPECT_FLOAT_EQ(t->weight(0, 1), 0.5f);
    EXPECT_FLOAT_EQ(t->neutral[1], 0.0f);
    const std::vector<float> all = t->rigWeights(1);
    ASSERT_EQ(all.size(), kShapeCount);
    EXPECT_FLOAT_EQ(all[*indexOf("jawOpen")], 0.75f);
    EXPECT_FLOAT_EQ(all[*indexOf("mouthSmileLeft")], 0.0f);

    const std::string text = formatLabels(t.value());
    EXPECT_EQ(text.substr(0, text.find('\n')), "frame,time,jawOpen,visemeAA,neutral");
    const Result<LabelTable> again = parseLabels(text, "again.csv");
    ASSERT_TRUE(again.ok()) << again.error().message;
    EXPECT_EQ(again->weights, t->weights);
    EXPECT_EQ(again->frames, t->frames);
}

TEST(LabelTable, QuotedFieldsAsSpreadsheetsWriteThem) {
    const Result<LabelTable> t =
        parseLabels("\"frame\",\"time\",\"jawOpen\",\"neutral\"\r\n\"0\",\"0\",\"0.5\",\"1\"\r\n", "q.csv");
    ASSERT_TRUE(t.ok()) << t.error().message;
    EXPECT_FLOAT_EQ(t->weight(0, 0), 0.5f);
}

TEST(LabelTable, TheWholeRigRoundTripsThroughAFile) {
    LabelTable t = LabelTable::wholeRig();
    std::vector<float> row(kShapeCount);
    for (std::size_t i = 0; i < kShapeCount; ++i) {
        row[i] = static_cast<float>(i) / kShapeCount;
    }
    t.append(0, 0.0, row, 1.0f);
    t.append(3, 0.1, row, 0.0f);
    const std::string header = formatLabels(t).substr(0, formatLabels(t).find('\n'));
    EXPECT_EQ(header.substr(0, 17), "frame,time,jawOpe");
    EXPECT_EQ(header.substr(header.size() - 8), ",neutral");

    testing::TempDir dir("rig_labels");
    ASSERT_TRUE(writeLabels(dir.path() / "all.csv", t).ok());
    const Result<LabelTable> back = readLabels(dir.path() / "all.csv");
    ASSERT_TRUE(back.ok()) << back.error().message;
    EXPECT_EQ(back->shapes.size(), kShapeCount);
    EXPECT_EQ(back->frames, (std::vector<long>{0, 3}));
    for (std::size_t i = 0; i < kShapeCount; ++i) {
        EXPECT_NEAR(back->weight(1, i), row[i], 1e-6);
    }
    EXPECT_EQ(formatLabels(back.value()), formatLabels(t));
}

TEST(LabelTable, BadFilesSayWhatIsWrongAndWhere) {
    EXPECT_NE(errorOf("").find("labels.csv is empty"), std::string::npos);
    EXPECT_NE(errorOf("frame,time,jawOpen,smile,neutral\n").find("'smile', which is not frame, time, neutral or a rig"),
              std::string::npos);
    EXPECT_NE(errorOf("frame,time,jawOpen\n0,0,0\n").find("needs frame, time, neutral"), std::string::npos);
    EXPECT_NE(errorOf("frame,time,neutral\n0,0,0\n").find("at least one rig shape"), std::string::npos);
    EXPECT_NE(errorOf("frame,time,jawOpen,jawOpen,neutral\n").find("appears twice"), std::string::npos);
    EXPECT_NE(errorOf("frame,time,jawOpen,neutral\n0,0,0.5\n").find("line 2: 3 fields, but the header has 4"),
              std::string::npos);
    EXPECT_NE(errorOf("frame,time,jawOpen,neutral\n0,0,abc,0\n").find("line 2: jawOpen = 'abc' is not a weight"),
              std::string::npos);
    EXPECT_NE(errorOf("frame,time,jawOpen,neutral\n0,0,1.5,0\n").find("not a weight in [0, 1]"), std::string::npos);
    EXPECT_NE(errorOf("frame,time,jawOpen,neutral\n0,0,nan,0\n").find("not a weight"), std::string::npos);
    EXPECT_NE(errorOf("frame,time,jawOpen,neutral\n0,x,0,0\n").find("time 'x'"), std::string::npos);
    EXPECT_NE(errorOf("frame,time,jawOpen,neutral\n1,0.1,0,0\n0,0.2,0,0\n")
                  .find("line 3: frames and times must "
                        "increase"),
              std::string::npos);
    EXPECT_NE(errorOf("frame,time,jawOpen,neutral\n").find("no frames"), std::string::npos);
    EXPECT_NE(errorOf("frame,time,jawOpen,neutral\n0,0,0,2\n").find("neutral '2'"), std::string::npos);
    EXPECT_NE(errorOf("frame,time,jawOpen,neutral\n0,0,\"0.5,0\n").find("not a valid CSV file"), std::string::npos);
    EXPECT_NE(readLabels("/nonexistent/labels.csv").error().message.find("/nonexistent/labels.csv"), std::string::npos);
}

// The streaming reader gives each row as soon as its line is complete: what `vkface render --weights -`
// needs from a pipe.
TEST(LabelReader, StreamsRowsAsTheyArrive) {
    std::stringstream pipe;
    pipe << "frame,time,mouthSmileLeft,jawOpen,neutral\n";
    auto reader = LabelReader::open(pipe, "stdin");
    ASSERT_TRUE(reader) << reader.error().message;
    EXPECT_EQ(reader->missingShapes().size(), kShapeCount - 2);

    pipe.clear();
    pipe << "0,0.000,0.25,1,0\n";
    auto first = reader->next();
    ASSERT_TRUE(first && first->has_value()) << (first ? "end" : first.error().message);
    EXPECT_EQ((*first)->frame, 0);
    const std::vector<float> weights = reader->rigWeights(**first);
    EXPECT_FLOAT_EQ(weights[*indexOf("jawOpen")], 1.0f);
    EXPECT_FLOAT_EQ(weights[*indexOf("mouthSmileLeft")], 0.25f);
    EXPECT_FLOAT_EQ((*first)->neutral, 0.0f);

    pipe.clear();
    pipe << "\n1, 0.033 ,0,0.5,1\n";
    auto second = reader->next();
    ASSERT_TRUE(second && second->has_value()) << (second ? "end" : second.error().message);
    EXPECT_DOUBLE_EQ((*second)->time, 0.033);
    EXPECT_FLOAT_EQ((*second)->neutral, 1.0f);
    auto end = reader->next();
    ASSERT_TRUE(end);
    EXPECT_FALSE(end->has_value());
}

TEST(LabelReader, ABadRowNamesTheSourceAndLine) {
    std::istringstream in("frame,time,jawOpen,neutral\n0,0,0.5,0\n1,0.1,wide,0\n");
    auto reader = LabelReader::open(in, "labels.csv");
    ASSERT_TRUE(reader);
    ASSERT_TRUE(reader->next());
    auto bad = reader->next();
    ASSERT_FALSE(bad);
    EXPECT_NE(bad.error().message.find("labels.csv, line 3: jawOpen = 'wide'"), std::string::npos)
        << bad.error().message;
}

} // namespace
} // namespace vkface::rig
