// The live view's parts on their own (issue #15): the HTTP server over real loopback
// sockets (its limits, its stream's two kinds of message), the steering requests' checks,
// and a whole in-process match steered over HTTP. The page in a browser is tested in
// tests/integration/live_view_test.cpp.

#include <atomic>
#include <chrono>
#include <string>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "server/harness/inproc_link.hpp"
#include "server/run/match_runner.hpp"
#include "server/view/http_server.hpp"
#include "server/view/steering.hpp"
#include "tests/server/loopback_http.hpp"

namespace omni::server::view {
namespace {

using ::testing::HasSubstr;

using test::http_exchange;

std::string post(std::uint16_t port, const std::string& body, const std::string& token) {
  return http_exchange(port, "POST /steer HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n" +
                            (token.empty() ? std::string() : "X-Omniteam-Token: " + token + "\r\n") +
                            "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body);
}

constexpr ssl::UdpAddress kAnyLoopbackPort{0x7f000001u, 0};

TEST(HttpRequestHead, ParsesMethodPathQueryAndHeadersAndSaysWhatIsWrong) {
  Result<HttpRequest> r = parse_request_head("GET /stream?x=1 HTTP/1.1\r\nHost: a\r\nX-Omniteam-Token:  abc \r\n");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r.value().method, "GET");
  EXPECT_EQ(r.value().path, "/stream");
  EXPECT_EQ(r.value().query, "x=1");
  ASSERT_NE(r.value().header("x-omniteam-token"), nullptr);
  EXPECT_EQ(*r.value().header("x-omniteam-token"), "abc");
  EXPECT_EQ(r.value().header("cookie"), nullptr);
  EXPECT_THAT(parse_request_head("GET /\r\n").error().message, HasSubstr("METHOD TARGET VERSION"));
  EXPECT_THAT(parse_request_head("GET / HTTP/2\r\n").error().message, HasSubstr("HTTP version"));
  EXPECT_THAT(parse_request_head("GET x HTTP/1.1\r\n").error().message, HasSubstr("not a path"));
  EXPECT_THAT(parse_request_head("GET / HTTP/1.1\r\nno colon here\r\n").error().message, HasSubstr("colon"));
}

TEST(HttpServer, ServesThePageAnswersSteeringAndRefusesWhatIsTooBigMalformedOrUnknown) {
  std::string seen_body;
  Result<std::unique_ptr<HttpServer>> opened = HttpServer::open(kAnyLoopbackPort, "<html>page</html>", [&](const HttpRequest& r) {
    seen_body = r.body;
    return HttpAnswer{200, "application/json", "{\"ok\":true}"};
  });
  ASSERT_TRUE(opened.ok()) << opened.error().message;
  HttpServer& server = *opened.value();
  const std::uint16_t port = server.port();
  ASSERT_GT(port, 0);
  const std::string page = http_exchange(port, "GET / HTTP/1.1\r\nHost: x\r\n\r\n");
  EXPECT_THAT(page, HasSubstr("HTTP/1.1 200 OK"));
  EXPECT_THAT(page, HasSubstr("Content-Type: text/html"));
  EXPECT_THAT(page, HasSubstr("<html>page</html>"));
  // A body that arrives after the head is read whole.
  const std::string body(3000, 'b');
  EXPECT_THAT(post(port, body, ""), HasSubstr("200 OK"));
  EXPECT_EQ(seen_body, body);
  EXPECT_THAT(http_exchange(port, "GET /nothing HTTP/1.1\r\n\r\n"), HasSubstr("404"));
  EXPECT_THAT(http_exchange(port, "POST / HTTP/1.1\r\nContent-Length: 0\r\n\r\n"), HasSubstr("405"));
  EXPECT_THAT(http_exchange(port, "GET /steer HTTP/1.1\r\n\r\n"), HasSubstr("405"));
  EXPECT_THAT(http_exchange(port, "POST /steer HTTP/1.1\r\n\r\n"), HasSubstr("411"));
  EXPECT_THAT(http_exchange(port, "POST /steer HTTP/1.1\r\nContent-Length: 99999\r\n\r\n"), HasSubstr("413"));
  EXPECT_THAT(http_exchange(port, "POST /steer HTTP/1.1\r\nContent-Length: 12x\r\n\r\n"), HasSubstr("411"));
  EXPECT_THAT(http_exchange(port, "GARBAGE\r\n\r\n"), HasSubstr("400"));
  EXPECT_THAT(http_exchange(port, "GET / HTTP/1.1\r\nX: " + std::string(9000, 'x') + "\r\n\r\n"), HasSubstr("431"));
  const HttpStats stats = server.stats();
  EXPECT_EQ(stats.pages, 1u);
  EXPECT_EQ(stats.steer_requests, 1u);
  EXPECT_GE(stats.bad_requests, 5u);
}

TEST(HttpServer, AStreamGetsOnlyTheNewestLatestMessageButEveryOrderedOneInOrder) {
  Result<std::unique_ptr<HttpServer>> opened =
      HttpServer::open(kAnyLoopbackPort, "", [](const HttpRequest&) { return HttpAnswer{}; });
  ASSERT_TRUE(opened.ok());
  HttpServer& server = *opened.value();
  for (int k = 0; k < 50; ++k) {
    server.publish_latest("frame", "{\"k\":" + std::to_string(k) + "}");
    server.publish_ordered("events", std::to_string(k));
  }
  const std::string stream = http_exchange(server.port(), "GET /stream HTTP/1.1\r\n\r\n", 0.6);
  EXPECT_THAT(stream, HasSubstr("Content-Type: text/event-stream"));
  EXPECT_THAT(stream, HasSubstr("event: frame\ndata: {\"k\":49}\n\n"));
  EXPECT_THAT(stream, ::testing::Not(HasSubstr("{\"k\":48}"))) << "older frames were replaced, not queued";
  std::size_t at = 0;
  for (int k = 0; k < 50; ++k) {
    const std::string message = "event: events\ndata: " + std::to_string(k) + "\n\n";
    const std::size_t found = stream.find(message, at);
    ASSERT_NE(found, std::string::npos) << "ordered message " << k << " missing or out of order";
    at = found + message.size();
  }
}

TEST(Steering, EachActionIsCheckedAgainstTheMatchAndTheErrorSaysWhatIsWrong) {
  const ssl::RobotIdentity robots[] = {{true, 0}, {true, 1}, {false, 0}};
  const int wheels[] = {4, 3, 4};
  SteerContext context{robots, wheels, field::FieldSpec::division_b(), Clock::lockstep};
  const auto ok = [&](const std::string& body) {
    Result<SteerAction> a = parse_steering(body, context);
    EXPECT_TRUE(a.ok()) << body << ": " << (a ? "" : a.error().message);
    return a ? a.value() : SteerAction{};
  };
  const auto refused = [&](const std::string& body) {
    Result<SteerAction> a = parse_steering(body, context);
    EXPECT_FALSE(a.ok()) << body;
    return a ? std::string() : a.error().message;
  };
  EXPECT_EQ(ok(R"({"action":"pause"})").kind, SteerAction::Kind::pause);
  EXPECT_EQ(ok(R"({"action":"step","frames":3})").frames, 3);
  EXPECT_TRUE(ok(R"({"action":"speed","speed":"max"})").flat_out);
  EXPECT_DOUBLE_EQ(ok(R"({"action":"speed","speed":"0.25"})").speed, 0.25);
  const SteerAction placed = ok(R"({"action":"place_robot","team":"yellow","number":0,"x_m":1,"y_m":-1,"orientation_rad":7})");
  EXPECT_EQ(placed.robot, 2);
  EXPECT_NEAR(placed.orientation_rad, 7 - 2 * M_PI, 1e-12);
  const SteerAction fault = ok(R"({"action":"fault","team":"blue","number":1,"wheel":3,"kind":"motor_weak","torque_scale":0.3})");
  EXPECT_EQ(fault.fault.robot, 1);
  EXPECT_EQ(fault.fault.wheel, 2);
  EXPECT_EQ(fault.fault.kind, field::FaultKind::motor_weak);
  EXPECT_DOUBLE_EQ(fault.fault.torque_scale, 0.3);
  EXPECT_THAT(refused("not json"), HasSubstr("not a JSON object"));
  EXPECT_THAT(refused(R"({"action":"jump"})"), HasSubstr("'jump' is not"));
  EXPECT_THAT(refused(R"({"action":"step","frames":0})"), HasSubstr("frames"));
  EXPECT_THAT(refused(R"({"action":"speed","speed":20})"), HasSubstr("0.05 … 10"));
  EXPECT_THAT(refused(R"({"action":"place_ball","x_m":9,"y_m":0})"), HasSubstr("not on the floor"));
  EXPECT_THAT(refused(R"({"action":"place_ball","x_m":"1","y_m":0})"), HasSubstr("x_m: not a number"));
  EXPECT_THAT(refused(R"({"action":"place_robot","team":"blue","number":7,"x_m":0,"y_m":0,"orientation_rad":0})"),
              HasSubstr("blue has no robot 7"));
  EXPECT_THAT(refused(R"({"action":"fault","team":"blue","number":1,"wheel":4,"kind":"motor_open"})"),
              HasSubstr("blue 1 has 3 wheels, 1 … 3"));
  EXPECT_THAT(refused(R"({"action":"fault","team":"blue","number":0,"wheel":1,"kind":"melted"})"), HasSubstr("'melted' is not"));
  EXPECT_THAT(refused(R"({"action":"fault","team":"blue","number":0,"wheel":1,"kind":"motor_weak","torque_scale":2})"),
              HasSubstr("torque_scale"));
  context.clock = Clock::realtime;
  EXPECT_THAT(refused(R"({"action":"speed","speed":"max"})"), HasSubstr("lockstep"));
}

// A whole in-process match held from the start and steered over HTTP: the token decides,
// each action is counted, and the match runs to its end once resumed.
TEST(LiveViewMatch, SteeringOverHttpNeedsTheTokenAndReachesTheMatch) {
  MatchRunOptions options;
  options.match.robots_per_team = 2;
  options.match.referee.half_s = 1.0;
  options.inproc_agents = true;
  options.progress_interval_s = 0;
  options.view.enabled = true;
  options.view.listen = kAnyLoopbackPort;
  options.view.start_paused = true;
  MatchRunHooks hooks = MatchRunHooks::in_process(inproc_agents());
  std::string steering_link;
  std::atomic<std::uint16_t> ready_port{0};  // set once the link is written
  hooks.view_ready = [&](const std::string& steer, const std::string& watch) {
    steering_link = steer;
    ready_port = static_cast<std::uint16_t>(std::stoi(watch.substr(watch.rfind(':') + 1)));
  };
  std::thread steer([&] {
    for (int k = 0; k < 500 && ready_port == 0; ++k) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    const std::uint16_t port = ready_port;
    const std::string token = steering_link.substr(steering_link.find("#token=") + 7);
    EXPECT_THAT(post(port, R"({"action":"resume"})", ""), HasSubstr("403"));
    std::string wrong = token;
    wrong[0] = wrong[0] == '0' ? '1' : '0';  // one character off
    EXPECT_THAT(post(port, R"({"action":"resume"})", wrong), HasSubstr("403"));
    EXPECT_THAT(post(port, R"({"action":"place_ball","x_m":0.5,"y_m":0.5})", token), HasSubstr("200"));
    EXPECT_THAT(post(port, R"({"action":"place_robot","team":"blue","number":0,"x_m":-2,"y_m":1.5,"orientation_rad":1})", token),
                HasSubstr("200"));
    EXPECT_THAT(post(port, R"({"action":"fault","team":"yellow","number":1,"wheel":2,"kind":"encoder_dead"})", token), HasSubstr("200"));
    EXPECT_THAT(post(port, R"({"action":"fault","team":"yellow","number":1,"wheel":9,"kind":"encoder_dead"})", token), HasSubstr("400"));
    EXPECT_THAT(post(port, R"({"action":"resume"})", token), HasSubstr("200"));
  });
  Result<nlohmann::json> summary = run_match(options, hooks);
  steer.join();
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  const nlohmann::json& view = summary.value()["view"];
  EXPECT_EQ(view["steering"]["forbidden"], 2);
  EXPECT_EQ(view["steering"]["invalid"], 1);
  EXPECT_EQ(view["steering"]["accepted"], 4);
  EXPECT_EQ(view["steering"]["placements"], 2);
  EXPECT_EQ(view["steering"]["faults"], 1);
  EXPECT_TRUE(summary.value()["finished"].get<bool>()) << "resumed, the match ran to its end";
  EXPECT_GT(view["frames"].get<int>(), 0);
}

}  // namespace
}  // namespace omni::server::view
