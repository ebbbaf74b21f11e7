#pragma once
// The live view's web server: HTTP/1.1 on its own thread (standalone Asio, one
// io_context), for a few browsers on the same machine. Three things are served:
//   GET /        the page (text/html)
//   GET /stream  Server-Sent Events: "latest" messages (only the newest of each name is
//                kept: a browser that reads slowly skips frames, nothing piles up) and
//                "ordered" messages (every one, in order, the last kKeepOrdered kept: a
//                browser too far behind is told how many it missed)
//   POST /steer  a JSON body handed to the handler, its answer sent back
// Why Server-Sent Events and not WebSocket: the stream goes one way (server → page) and
// steering is a handful of small POSTs, so plain HTTP does it, with the browser's own
// reconnection, and no library beyond Asio (which the project has) is needed.
//
// Everything a client sends is bounded before use: the request head (kMaxHeadBytes), the
// body (kMaxBodyBytes, by its Content-Length), the connections (kMaxConnections) and
// streams (kMaxStreams) at once, and the time a client may take to send its request
// (kRequestTimeoutS). A request over a limit is answered with its status (431, 413, 503,
// 408) and the connection closed.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/result.hpp"
#include "server/ssl/udp_sender.hpp"

namespace omni::server::view {

inline constexpr std::size_t kMaxHeadBytes = 8192;
inline constexpr std::size_t kMaxBodyBytes = 16384;
inline constexpr int kMaxConnections = 32;
inline constexpr int kMaxStreams = 8;
inline constexpr double kRequestTimeoutS = 10.0;
inline constexpr std::size_t kKeepOrdered = 4096;

struct HttpRequest {
  std::string method;
  std::string path;   ///< without the query
  std::string query;  ///< after '?', as sent
  std::vector<std::pair<std::string, std::string>> headers;  ///< names in lower case, values trimmed
  std::string body;
  /// The header's value (the first of that name), or null.
  const std::string* header(std::string_view lower_case_name) const;
};

struct HttpAnswer {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
};

/// Parses a request head: "METHOD /path?query HTTP/1.x", then "Name: value" lines, up to
/// and without the empty line. Errors say what is wrong (a request line that is not three
/// words, a version other than HTTP/1.0 or 1.1, a header line without a colon, a target
/// that is not a path).
Result<HttpRequest> parse_request_head(std::string_view head);

struct HttpStats {
  std::uint64_t connections = 0;     ///< accepted
  std::uint64_t refused_busy = 0;    ///< refused: kMaxConnections or kMaxStreams were open
  std::uint64_t bad_requests = 0;    ///< answered 4xx for the request itself (malformed, too big, too slow)
  std::uint64_t pages = 0;           ///< GET / answered
  std::uint64_t streams = 0;         ///< streams opened
  std::uint64_t steer_requests = 0;  ///< POST /steer handed to the handler
  std::uint64_t messages_sent = 0;   ///< stream messages written (latest and ordered)
  std::uint64_t latest_skipped = 0;  ///< latest messages replaced before a stream could take them
  std::uint64_t ordered_missed = 0;  ///< ordered messages a stream fell too far behind for
};

class HttpServer {
 public:
  /// Called on the server's thread with each POST /steer; must not block for long.
  using Handler = std::function<HttpAnswer(const HttpRequest&)>;

  /// Binds `listen` (port 0: any free port) and starts the thread. Errors: it cannot be bound.
  static Result<std::unique_ptr<HttpServer>> open(const ssl::UdpAddress& listen, std::string page, Handler steer);
  /// Stops the thread and closes every connection.
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  std::uint16_t port() const;
  /// The newest message of this name ("frame", "clock"), replacing one not yet sent. Any thread.
  void publish_latest(const std::string& name, std::string data);
  /// A message every stream gets, in order. Any thread.
  void publish_ordered(const std::string& name, std::string data);
  HttpStats stats() const;

  struct Impl;

 private:
  explicit HttpServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace omni::server::view
