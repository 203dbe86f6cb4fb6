// The OSC mappings made from the rig's name tables, and mapping files with their errors.
#include "stream/osc_mapping.hpp"

#include <gtest/gtest.h>

#include <set>

namespace vkface::stream {
namespace {

const std::vector<OscTarget>& targetsOf(const OscMapping& m, std::string_view name) {
    return m.shapes[rig::indexOf(name).value()];
}

std::vector<std::string> addresses(const OscMapping& m, std::string_view name) {
    std::vector<std::string> a;
    for (const OscTarget& t : targetsOf(m, name)) {
        a.push_back(t.address);
    }
    return a;
}

TEST(OscMapping, BabbleUsesBabblesNames) {
    const OscMapping m = defaultOscMapping(OscScheme::Babble);
    EXPECT_EQ(addresses(m, "jawOpen"), std::vector<std::string>{"/jawOpen"});
    EXPECT_EQ(addresses(m, "mouthClose"), std::vector<std::string>{"/mouthClose"});
    EXPECT_EQ(addresses(m, "cheekPuff"), (std::vector<std::string>{"/cheekPuffLeft", "/cheekPuffRight"}));
    EXPECT_EQ(addresses(m, "cheekSuck"), (std::vector<std::string>{"/cheekSuckLeft", "/cheekSuckRight"}));
    EXPECT_EQ(addresses(m, "tongueUp"), std::vector<std::string>{"/tongueUp"});
    EXPECT_EQ(addresses(m, "tongueBack"), std::vector<std::string>{"/tongueSquish"});
    const auto& lid = targetsOf(m, "eyeBlinkRight");
    ASSERT_EQ(lid.size(), 1u);
    EXPECT_EQ(lid[0].address, "/RightEyeLid");
    EXPECT_EQ(lid[0].scale * 0.25f + lid[0].offset, 0.75f); // openness
    // No counterpart in Babble's names: not sent.
    for (const char* name : {"visemeAA", "visemeFF", "mouthTightenLeft", "jawClench", "cheekSquintLeft",
                             "eyeSquintLeft", "browInnerUp", "browDown", "mouthLowerLipBite"}) {
        EXPECT_TRUE(targetsOf(m, name).empty()) << name;
    }
    std::set<std::string> unique;
    for (const auto& targets : m.shapes) {
        for (const OscTarget& t : targets) {
            EXPECT_TRUE(unique.insert(t.address).second) << t.address << " twice";
        }
    }
    EXPECT_EQ(m.addressCount(), 40u); // 38 mouth addresses of Babble's 45, and the two lids
}

TEST(OscMapping, VrchatSendsEveryUnifiedName) {
    const OscMapping m = defaultOscMapping(OscScheme::VrchatV2);
    EXPECT_EQ(addresses(m, "browOuterUp"), (std::vector<std::string>{"/avatar/parameters/v2/BrowOuterUpLeft",
                                                                     "/avatar/parameters/v2/BrowOuterUpRight"}));
    EXPECT_EQ(addresses(m, "mouthPucker").size(), 4u);
    std::size_t unified = 0;
    for (const rig::Blendshape& s : rig::shapes()) {
        for (std::string_view name : s.unified) {
            unified += name.empty() ? 0 : 1;
        }
    }
    EXPECT_EQ(m.addressCount(), unified);
    EXPECT_TRUE(targetsOf(m, "visemeOH").empty());
    EXPECT_EQ(defaultOscPort(OscScheme::VrchatV2), 9000);
    EXPECT_EQ(defaultOscPort(OscScheme::Babble), 8888);
}

TEST(OscMapping, TheListSaysWhatIsNotSent) {
    const std::string list = describeOscMapping(defaultOscMapping(OscScheme::Babble), "babble");
    EXPECT_NE(list.find("cheekPuff            /cheekPuffLeft  /cheekPuffRight"), std::string::npos) << list;
    EXPECT_NE(list.find("/LeftEyeLid (-1 * w + 1)"), std::string::npos) << list;
    EXPECT_NE(list.find("not sent (19): visemeFF visemeSS"), std::string::npos) << list;
}

TEST(OscMapping, FileErrorsNameTheFileAndTheField) {
    const OscMapping base = defaultOscMapping(OscScheme::Babble);
    auto error = [&](std::string_view json) {
        auto r = parseOscMapping(json, "map.json", base);
        EXPECT_FALSE(r.ok()) << json;
        return r.ok() ? std::string() : r.error().message;
    };
    EXPECT_NE(error("{").find("map.json: not valid JSON"), std::string::npos);
    EXPECT_NE(error("[]").find("map.json: expected a JSON object"), std::string::npos);
    EXPECT_NE(error(R"({"shape": {}})").find("unknown field \"shape\""), std::string::npos);
    EXPECT_NE(error(R"({"replace": 1, "shapes": {}})").find("map.json: replace"), std::string::npos);
    EXPECT_NE(error(R"({"shapes": {"jawOpn": "/j"}})").find("\"jawOpn\" is not a rig shape"), std::string::npos);
    EXPECT_NE(error(R"({"shapes": {"jawOpen": "jaw"}})").find("map.json: shapes.jawOpen: \"jaw\" is not an OSC"),
              std::string::npos);
    EXPECT_NE(error(R"({"shapes": {"jawOpen": ["/a", "/b c"]}})").find("shapes.jawOpen[1]"), std::string::npos);
    EXPECT_NE(error(R"({"shapes": {"jawOpen": {"address": "/a", "scale": "2"}}})").find("shapes.jawOpen.scale"),
              std::string::npos);
    EXPECT_NE(error(R"({"shapes": {"jawOpen": {"adress": "/a"}}})").find("unknown field \"adress\""),
              std::string::npos);
    EXPECT_NE(error(R"({"shapes": {"jawOpen": 3}})").find("shapes.jawOpen: expected an address"), std::string::npos);
    auto missing = loadOscMapping("/nonexistent/map.json", base);
    ASSERT_FALSE(missing.ok());
    EXPECT_NE(missing.error().message.find("/nonexistent/map.json"), std::string::npos);
}

TEST(OscMapping, ReplaceStartsFromNothing) {
    auto r = parseOscMapping(R"({"replace": true, "shapes": {"jawOpen": "/jaw"}})", "map.json",
                             defaultOscMapping(OscScheme::Babble));
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(r->addressCount(), 1u);
    EXPECT_EQ(addresses(*r, "jawOpen"), std::vector<std::string>{"/jaw"});
}

} // namespace
} // namespace vkface::stream
