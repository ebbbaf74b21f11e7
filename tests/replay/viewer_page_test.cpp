// The viewer page's data (replay/viewer): the frames as whole numbers in the page's units,
// the wheel columns within their 16 bits whatever a crafted log holds, and a page in each
// mode with its own script and nothing that can end the data early.

#include <cmath>
#include <limits>
#include <sstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "replay/viewer/viewer_page.hpp"

namespace omni::replay {
namespace {

using ::testing::HasSubstr;

WorldFrame two_robots() {
  WorldFrame f;
  f.tick = 1700;
  f.time_s = 1.7;
  f.ball = {1.2345, -0.5, 0, 0};
  f.blue_goals = 2;
  f.game_state = 2;
  RobotFrame a;
  a.x_m = -1.0;
  a.y_m = 0.25;
  a.orientation_rad = 1.5;
  a.health = 2;
  a.slip_residual_mps = 0.123;
  a.wheel_count = 4;
  a.wheel_speed_radps = {12.34, -5.0, 1000.0, std::numeric_limits<double>::quiet_NaN()};
  a.voltage_v = {24.0, -24.0, 0.5, 1e9};
  a.current_a = {9.0, -1.25, 0.0, -1e9};
  RobotFrame b;
  b.present = false;
  b.wheel_count = 3;
  f.robots = {a, b};
  return f;
}

TEST(ViewerColumns, FramesBecomeWholeNumbersInThePagesUnitsAndWheelValuesStayWithin16Bits) {
  ViewerColumns columns;
  const WorldFrame frame = two_robots();
  columns.add(frame);
  EXPECT_EQ(columns.frames(), 1u);
  EXPECT_EQ(columns.numbers(), 7u + 6 * 2 + 3 * (4 + 3));
  EXPECT_EQ(ViewerColumns::numbers_of(frame), columns.numbers());
  std::ostringstream out;
  columns.write_json(out, 3);  // a third robot of the header that no frame had
  const nlohmann::json j = nlohmann::json::parse(out.str());
  EXPECT_EQ(j["t"], nlohmann::json::array({1.7}));
  EXPECT_EQ(j["tick"], nlohmann::json::array({1700}));
  EXPECT_EQ(j["ball"], nlohmann::json::array({1235, -500}));
  EXPECT_EQ(j["score"], nlohmann::json::array({2, 0}));
  EXPECT_EQ(j["robots"], nlohmann::json::array({1, -1000, 250, 1500, 2, 123, 0, 0, 0, 0, 0, 0}));
  EXPECT_EQ(j["wheels"][0], nlohmann::json::array({1234, -500, 32767, 0})) << "1000 rad/s clamped, NaN as 0";
  EXPECT_EQ(j["volts"][0], nlohmann::json::array({2400, -2400, 50, 32767}));
  EXPECT_EQ(j["amps"][0], nlohmann::json::array({900, -125, 0, -32767}));
  EXPECT_EQ(j["wheels"][1].size(), 3u);
  EXPECT_TRUE(j["wheels"][2].empty());
  columns.clear();
  EXPECT_EQ(columns.frames(), 0u);
  EXPECT_EQ(columns.numbers(), 0u);
}

TEST(ViewerPage, EachModeHasItsOwnScriptAndTheDataCannotEndItsElement) {
  proto::log::LogHeader header;
  header.mutable_settings()->set_blue_strategy("</script><script>alert(1)</script>");
  header.add_robots()->set_team("blue");
  ViewerColumns columns;
  for (const ViewerMode mode : {ViewerMode::replay, ViewerMode::live}) {
    std::ostringstream page;
    write_viewer_page(page, mode, viewer_description(header), columns, 1);
    const std::string text = page.str();
    const auto data = text.find("<script id=\"data\"");
    ASSERT_NE(data, std::string::npos);
    EXPECT_EQ(text.find('<', data + 20), text.find("</script>", data)) << "nothing in the data starts markup";
    EXPECT_THAT(text, HasSubstr(mode == ViewerMode::live ? "new EventSource(\"stream\")" : "getElementById(\"slider\")"));
    EXPECT_THAT(text, ::testing::Not(HasSubstr(mode == ViewerMode::live ? "getElementById(\"slider\");\nslider.max" : "EventSource")));
    EXPECT_THAT(text, HasSubstr(std::string("\"mode\":\"") + (mode == ViewerMode::live ? "live" : "replay") + "\""));
  }
}

}  // namespace
}  // namespace omni::replay
