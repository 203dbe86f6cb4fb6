#include "align/time_map.hpp"

#include <gtest/gtest.h>

namespace vkface::align {
namespace {

TEST(TimeMap, InterpolatesAndClamps) {
    Result<TimeMap> m = TimeMap::fromKnots({0, 1, 3}, {0, 2, 3});
    ASSERT_TRUE(m.ok());
    EXPECT_DOUBLE_EQ((*m)(0.5), 1.0);
    EXPECT_DOUBLE_EQ((*m)(2.0), 2.5);
    EXPECT_DOUBLE_EQ((*m)(-1.0), 0.0);
    EXPECT_DOUBLE_EQ((*m)(10.0), 3.0);
    EXPECT_DOUBLE_EQ((*m)(1.0), 2.0);
}

TEST(TimeMap, InverseUndoesTheMap) {
    const TimeMap m = TimeMap::fromKnots({0, 1, 3}, {0, 2, 3}).value();
    const TimeMap inv = m.inverse().value();
    for (double x : {0.0, 0.3, 1.0, 2.2, 3.0}) {
        EXPECT_NEAR(inv(m(x)), x, 1e-12);
    }
}

TEST(TimeMap, RejectsNonMonotoneKnotsAndFlatInverses) {
    EXPECT_FALSE(TimeMap::fromKnots({}, {}).ok());
    EXPECT_FALSE(TimeMap::fromKnots({0, 1}, {0}).ok());
    EXPECT_FALSE(TimeMap::fromKnots({0, 0}, {0, 1}).ok());
    EXPECT_FALSE(TimeMap::fromKnots({0, 1}, {1, 0}).ok());
    const TimeMap flat = TimeMap::fromKnots({0, 1, 2}, {0, 1, 1}).value();
    const Result<TimeMap> inv = flat.inverse();
    ASSERT_FALSE(inv.ok());
    EXPECT_NE(inv.error().message.find("flat"), std::string::npos);
}

} // namespace
} // namespace vkface::align
