#pragma once
// A headless Chromium driven the way a user drives it, for the live view's test: the
// DevTools protocol over the browser's own pipe (--remote-debugging-pipe: commands in on
// fd 3, answers out on fd 4, each a JSON message ended by a NUL byte), so real mouse
// events reach the page and the page's state can be read, with no library besides JSON.
// Every wait is bounded; the browser (its own process group) is killed at the end.

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

namespace omni::test {

/// "TMPDIR=<profile>/tmp", that directory made: Chromium's own temporary files (its
/// singleton socket's directory) then go inside the profile, removed with it, not into the
/// temp directory. For every Chromium a test starts.
inline std::string chromium_temp_environment(const std::string& profile) {
  const std::string own_temp = profile + "/tmp";
  std::filesystem::create_directories(own_temp);
  return "TMPDIR=" + own_temp;
}

/// The command line every Chromium of the tests starts with: headless, no sandbox (tests
/// may run as root), nothing fetched or synced, scrollbars hidden, one device pixel per CSS
/// pixel, its own profile `profile`, a window of `window` ("width,height"). Each test adds
/// its own flags and the page.
inline std::vector<std::string> chromium_arguments(const std::string& profile, const std::string& window) {
  return {"/usr/bin/chromium",
          "--headless",
          "--no-sandbox",
          "--disable-gpu",
          "--no-first-run",
          "--disable-background-networking",
          "--disable-component-update",
          "--disable-sync",
          "--hide-scrollbars",
          "--force-device-scale-factor=1",
          "--user-data-dir=" + profile,
          "--window-size=" + window};
}

class HeadlessBrowser {
 public:
  /// Starts Chromium on about:blank with its own profile directory `profile`.
  HeadlessBrowser(const std::string& profile, const std::string& window = "1500,1000") : profile_(profile) {
    std::filesystem::remove_all(profile_);
    // The environment and the command line are built before fork: after it, in a threaded
    // test, only async-signal-safe calls.
    std::vector<std::string> environment = {chromium_temp_environment(profile_)};
    for (char** entry = environ; *entry != nullptr; ++entry) {
      if (std::string(*entry).rfind("TMPDIR=", 0) != 0) environment.emplace_back(*entry);
    }
    std::vector<char*> envp;
    for (std::string& entry : environment) envp.push_back(entry.data());
    envp.push_back(nullptr);
    std::vector<std::string> arguments = chromium_arguments(profile_, window);
    arguments.insert(arguments.end(), {"--remote-debugging-pipe", "about:blank"});
    std::vector<char*> argv;
    for (std::string& argument : arguments) argv.push_back(argument.data());
    argv.push_back(nullptr);
    int to_browser[2], from_browser[2];
    if (::pipe(to_browser) != 0 || ::pipe(from_browser) != 0) return;
    pid_ = ::fork();
    if (pid_ == 0) {
      ::setpgid(0, 0);
      ::dup2(to_browser[0], 3);
      ::dup2(from_browser[1], 4);
      const int null = ::open("/dev/null", O_RDWR);
      ::dup2(null, 0);
      ::dup2(null, 1);
      ::dup2(null, 2);
      for (int fd = 5; fd < 1024; ++fd) ::close(fd);
      ::execve(argv[0], argv.data(), envp.data());
      ::_exit(127);
    }
    ::close(to_browser[0]);
    ::close(from_browser[1]);
    in_ = to_browser[1];
    out_ = from_browser[0];
  }
  ~HeadlessBrowser() {
    if (pid_ > 1) {
      ::kill(-pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    if (in_ >= 0) ::close(in_);
    if (out_ >= 0) ::close(out_);
    std::filesystem::remove_all(profile_);
  }
  HeadlessBrowser(const HeadlessBrowser&) = delete;
  HeadlessBrowser& operator=(const HeadlessBrowser&) = delete;

  bool started() const { return pid_ > 1 && in_ >= 0; }

  /// Opens `url` in a new tab and attaches to it. False if the browser does not answer.
  bool open(const std::string& url) {
    const nlohmann::json target = call("Target.createTarget", {{"url", url}}, false);
    if (!target.contains("result")) return false;
    const nlohmann::json attached =
        call("Target.attachToTarget", {{"targetId", target["result"]["targetId"]}, {"flatten", true}}, false);
    if (!attached.contains("result")) return false;
    session_ = attached["result"]["sessionId"].get<std::string>();
    return true;
  }

  /// The value of a JavaScript expression in the page (null if it throws or the browser is gone).
  nlohmann::json evaluate(const std::string& expression) {
    const nlohmann::json r = call("Runtime.evaluate", {{"expression", expression}, {"returnByValue", true}}, true);
    if (!r.contains("result") || r["result"].contains("exceptionDetails")) return nullptr;
    return r["result"]["result"].value("value", nlohmann::json());
  }
  /// The page's probe (<pre id="probe">), parsed; null before the page wrote one.
  nlohmann::json probe() {
    const nlohmann::json text = evaluate("document.getElementById('probe') ? document.getElementById('probe').textContent : ''");
    if (!text.is_string() || text.get<std::string>().empty()) return nullptr;
    return nlohmann::json::parse(text.get<std::string>(), nullptr, false);
  }
  /// Waits (up to timeout_s) until `ready` holds for the probe; returns the last probe read.
  template <class Ready>
  nlohmann::json wait_for(Ready ready, double timeout_s) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    nlohmann::json p;
    while (std::chrono::steady_clock::now() < end) {
      p = probe();
      if (p.is_object() && ready(p)) return p;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return p;
  }

  void mouse(const char* type, double x, double y, int buttons) {
    (void)call("Input.dispatchMouseEvent",
               {{"type", type}, {"x", x}, {"y", y}, {"button", "left"}, {"buttons", buttons}, {"clickCount", 1}}, true);
  }
  void click(double x, double y) {
    mouse("mousePressed", x, y, 1);
    mouse("mouseReleased", x, y, 0);
  }
  /// Presses at `from`, moves in steps to `to`, releases there.
  void drag(double from_x, double from_y, double to_x, double to_y) {
    mouse("mousePressed", from_x, from_y, 1);
    for (int k = 1; k <= 8; ++k) {
      mouse("mouseMoved", from_x + (to_x - from_x) * k / 8, from_y + (to_y - from_y) * k / 8, 1);
    }
    mouse("mouseReleased", to_x, to_y, 0);
  }
  /// Clicks the middle of the element with this id (false if there is none).
  bool click_element(const std::string& id) {
    const nlohmann::json r = evaluate("(() => { const e = document.getElementById('" + id +
                                      "'); if (!e) return null; const r = e.getBoundingClientRect(); "
                                      "return [r.left + r.width / 2, r.top + r.height / 2]; })()");
    if (!r.is_array()) return false;
    click(r[0].get<double>(), r[1].get<double>());
    return true;
  }
  /// Chooses `value` in the <select> with this id, as a user picking it does (a change event).
  bool choose(const std::string& id, const std::string& value) {
    const nlohmann::json r = evaluate("(() => { const s = document.getElementById('" + id + "'); if (!s) return false; s.value = '" +
                                      value + "'; s.dispatchEvent(new Event('change')); return s.value === '" + value + "'; })()");
    return r.is_boolean() && r.get<bool>();
  }

 private:
  // Sends one command and waits (up to 20 s) for its answer; events in between are dropped.
  nlohmann::json call(const std::string& method, const nlohmann::json& params, bool in_session) {
    if (!started()) return {};
    nlohmann::json message = {{"id", ++id_}, {"method", method}, {"params", params}};
    if (in_session) message["sessionId"] = session_;
    const std::string text = message.dump() + '\0';
    for (std::size_t sent = 0; sent < text.size();) {
      const ssize_t n = ::write(in_, text.data() + sent, text.size() - sent);
      if (n <= 0) return {};
      sent += static_cast<std::size_t>(n);
    }
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    for (;;) {
      for (auto nul = buffer_.find('\0'); nul != std::string::npos; nul = buffer_.find('\0')) {
        nlohmann::json answer = nlohmann::json::parse(buffer_.substr(0, nul), nullptr, false);
        buffer_.erase(0, nul + 1);
        if (answer.is_object() && answer.value("id", -1) == id_) return answer;
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now()).count();
      if (left <= 0) return {};
      pollfd p{out_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left)) <= 0) return {};
      char chunk[65536];
      const ssize_t n = ::read(out_, chunk, sizeof chunk);
      if (n <= 0) return {};
      buffer_.append(chunk, static_cast<std::size_t>(n));
    }
  }

  std::string profile_;
  pid_t pid_ = -1;
  int in_ = -1, out_ = -1;
  int id_ = 0;
  std::string session_;
  std::string buffer_;
};

}  // namespace omni::test
