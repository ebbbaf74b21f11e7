#include "server/view/http_server.hpp"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <deque>
#include <list>
#include <mutex>
#include <thread>

#include <asio.hpp>

namespace omni::server::view {
namespace {

using asio::ip::tcp;

std::string lower(std::string_view text) {
  std::string out(text);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string_view trim(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t' || text.back() == '\r')) text.remove_suffix(1);
  return text;
}

const char* reason_of(int status) {
  switch (status) {
    case 200: return "OK";
    case 400: return "Bad Request";
    case 403: return "Forbidden";
    case 404: return "Not Found";
    case 405: return "Method Not Allowed";
    case 408: return "Request Timeout";
    case 409: return "Conflict";
    case 411: return "Length Required";
    case 413: return "Content Too Large";
    case 429: return "Too Many Requests";
    case 431: return "Request Header Fields Too Large";
    case 503: return "Service Unavailable";
  }
  return "Error";
}

std::string response(const HttpAnswer& a) {
  return "HTTP/1.1 " + std::to_string(a.status) + " " + reason_of(a.status) + "\r\nContent-Type: " + a.content_type +
         "\r\nContent-Length: " + std::to_string(a.body.size()) +
         "\r\nCache-Control: no-store\r\nX-Content-Type-Options: nosniff\r\nConnection: close\r\n\r\n" + a.body;
}

HttpAnswer error_answer(int status, const std::string& message) {
  std::string escaped;
  for (char c : message) {
    if (c == '"' || c == '\\') escaped += '\\';
    if (static_cast<unsigned char>(c) >= 0x20) escaped += c;
  }
  return {status, "application/json", "{\"ok\":false,\"error\":\"" + escaped + "\"}"};
}

std::string sse(const std::string& name, const std::string& data) { return "event: " + name + "\ndata: " + data + "\n\n"; }

}  // namespace

const std::string* HttpRequest::header(std::string_view name) const {
  for (const auto& [key, value] : headers) {
    if (key == name) return &value;
  }
  return nullptr;
}

Result<HttpRequest> parse_request_head(std::string_view head) {
  HttpRequest request;
  const auto line_end = head.find("\r\n");
  const std::string_view line = head.substr(0, line_end);
  const auto first = line.find(' ');
  const auto second = first == std::string_view::npos ? first : line.find(' ', first + 1);
  if (first == std::string_view::npos || second == std::string_view::npos || line.find(' ', second + 1) != std::string_view::npos) {
    return Error{"the request line is not METHOD TARGET VERSION"};
  }
  request.method = std::string(line.substr(0, first));
  const std::string_view target = line.substr(first + 1, second - first - 1);
  const std::string_view version = line.substr(second + 1);
  if (version != "HTTP/1.1" && version != "HTTP/1.0") return Error{"HTTP version '" + std::string(version) + "' is not HTTP/1.0 or 1.1"};
  if (target.empty() || target.front() != '/') return Error{"the request target is not a path"};
  const auto q = target.find('?');
  request.path = std::string(target.substr(0, q));
  if (q != std::string_view::npos) request.query = std::string(target.substr(q + 1));
  std::string_view rest = line_end == std::string_view::npos ? std::string_view{} : head.substr(line_end + 2);
  while (!rest.empty()) {
    const auto end = rest.find("\r\n");
    const std::string_view header = rest.substr(0, end);
    rest = end == std::string_view::npos ? std::string_view{} : rest.substr(end + 2);
    if (header.empty()) break;
    const auto colon = header.find(':');
    if (colon == std::string_view::npos || colon == 0) return Error{"a header line has no name and colon"};
    if (request.headers.size() >= 64) return Error{"more than 64 header lines"};
    request.headers.emplace_back(lower(trim(header.substr(0, colon))), std::string(trim(header.substr(colon + 1))));
  }
  return request;
}

// ---- The server ------------------------------------------------------------------------

struct HttpServer::Impl {
  struct Connection;

  asio::io_context io;
  tcp::acceptor acceptor{io};
  std::string page;
  Handler steer;
  std::thread thread;

  // Shared with the publishing threads.
  mutable std::mutex mutex;
  struct Latest {
    std::string name;
    std::string data;
    std::uint64_t version = 0;
  };
  std::vector<Latest> latest;
  std::deque<std::pair<std::uint64_t, std::string>> ordered;  // (sequence, message)
  std::uint64_t next_ordered = 0;
  std::atomic<bool> wake_posted{false};
  HttpStats counters;

  // The io thread's own.
  std::list<std::weak_ptr<Connection>> streams;
  std::shared_ptr<int> open_connections = std::make_shared<int>(0);

  void count(std::uint64_t HttpStats::*field, std::uint64_t n = 1) {
    std::lock_guard lock(mutex);
    counters.*field += n;
  }
  void accept();
  void wake();
  void pump(const std::shared_ptr<Connection>& c);
};

struct HttpServer::Impl::Connection : std::enable_shared_from_this<Connection> {
  Connection(Impl& owner, tcp::socket accepted)
      : server(owner), open_count(owner.open_connections), socket(std::move(accepted)), timer(owner.io), buffer(kMaxHeadBytes) {
    ++*open_count;
  }
  ~Connection() { --*open_count; }

  Impl& server;
  std::shared_ptr<int> open_count;  // outlives the server's state while handlers are destroyed
  tcp::socket socket;
  asio::steady_timer timer;
  asio::streambuf buffer;
  std::string out;
  // A stream's progress.
  bool streaming = false;
  bool writing = false;
  std::vector<std::uint64_t> latest_sent;  // per latest name, the version sent
  std::uint64_t next_ordered = 0;

  void start() {
    timer.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(kRequestTimeoutS)));
    timer.async_wait([self = shared_from_this()](const asio::error_code& e) {
      if (e || self->streaming) return;
      self->server.count(&HttpStats::bad_requests);
      self->finish(error_answer(408, "the request took longer than 10 s to arrive"));
    });
    asio::async_read_until(socket, buffer, "\r\n\r\n", [self = shared_from_this()](const asio::error_code& e, std::size_t head) {
      self->on_head(e, head);
    });
  }

  void finish(const HttpAnswer& answer) {
    timer.cancel();
    out = response(answer);
    asio::async_write(socket, asio::buffer(out), [self = shared_from_this()](const asio::error_code&, std::size_t) {
      asio::error_code ignored;
      self->socket.shutdown(tcp::socket::shutdown_both, ignored);
      self->socket.close(ignored);
    });
  }

  void on_head(const asio::error_code& e, std::size_t head_bytes) {
    if (e == asio::error::not_found) {
      server.count(&HttpStats::bad_requests);
      return finish(error_answer(431, "the request head is longer than 8192 bytes"));
    }
    if (e) return;
    const std::string_view all(static_cast<const char*>(buffer.data().data()), buffer.size());
    Result<HttpRequest> parsed = parse_request_head(all.substr(0, head_bytes - 2));
    buffer.consume(head_bytes);
    if (!parsed) {
      server.count(&HttpStats::bad_requests);
      return finish(error_answer(400, parsed.error().message));
    }
    HttpRequest request = std::move(parsed).value();
    if (request.path == "/" || request.path == "/index.html") {
      if (request.method != "GET") return finish(error_answer(405, "the page is read with GET"));
      server.count(&HttpStats::pages);
      return finish({200, "text/html; charset=utf-8", server.page});
    }
    if (request.path == "/stream") {
      if (request.method != "GET") return finish(error_answer(405, "the stream is read with GET"));
      return open_stream();
    }
    if (request.path == "/steer") {
      if (request.method != "POST") return finish(error_answer(405, "steering is a POST"));
      const std::string* length = request.header("content-length");
      std::size_t bytes = 0;
      if (length == nullptr || length->empty() || length->size() > 6 ||
          !std::all_of(length->begin(), length->end(), [](char c) { return c >= '0' && c <= '9'; })) {
        server.count(&HttpStats::bad_requests);
        return finish(error_answer(411, "steering needs a Content-Length"));
      }
      bytes = std::stoul(*length);
      if (bytes > kMaxBodyBytes) {
        server.count(&HttpStats::bad_requests);
        return finish(error_answer(413, "a steering request is at most 16384 bytes"));
      }
      const std::size_t have = std::min(bytes, buffer.size());
      request.body.assign(static_cast<const char*>(buffer.data().data()), have);
      buffer.consume(have);
      if (request.body.size() == bytes) return answer(std::move(request));
      auto shared = std::make_shared<HttpRequest>(std::move(request));
      body_.resize(bytes - shared->body.size());
      asio::async_read(socket, asio::buffer(body_), [self = shared_from_this(), shared](const asio::error_code& read, std::size_t) {
        if (read) return;
        shared->body += self->body_;
        self->answer(std::move(*shared));
      });
      return;
    }
    finish(error_answer(404, "no " + request.path + " here: the page is /, its stream /stream, steering /steer"));
  }

  void answer(HttpRequest request) {
    server.count(&HttpStats::steer_requests);
    finish(server.steer(request));
  }

  void open_stream() {
    int open = 0;
    for (auto it = server.streams.begin(); it != server.streams.end();) {
      if (it->expired()) {
        it = server.streams.erase(it);
      } else {
        ++open;
        ++it;
      }
    }
    if (open >= kMaxStreams) {
      server.count(&HttpStats::refused_busy);
      return finish(error_answer(503, "8 streams are open already"));
    }
    timer.cancel();
    streaming = true;
    server.count(&HttpStats::streams);
    {
      std::lock_guard lock(server.mutex);
      next_ordered = server.ordered.empty() ? server.next_ordered : server.ordered.front().first;
    }
    server.streams.push_back(weak_from_this());
    out = "HTTP/1.1 200 OK\r\nContent-Type: text/event-stream\r\nCache-Control: no-store\r\nConnection: keep-alive\r\n\r\n";
    writing = true;
    asio::async_write(socket, asio::buffer(out), [self = shared_from_this()](const asio::error_code& e, std::size_t) {
      self->written(e);
    });
    // A closed stream is noticed by reading: a browser sends nothing more.
    asio::async_read(socket, asio::buffer(sink_), [self = shared_from_this()](const asio::error_code&, std::size_t) {
      asio::error_code ignored;
      self->socket.close(ignored);
    });
  }

  void written(const asio::error_code& e) {
    writing = false;
    if (e) {
      asio::error_code ignored;
      socket.close(ignored);
      return;
    }
    server.pump(shared_from_this());
  }

  std::string body_;
  char sink_[256];
};

void HttpServer::Impl::accept() {
  acceptor.async_accept([this](const asio::error_code& e, tcp::socket socket) {
    if (e == asio::error::operation_aborted) return;
    if (!e) {
      count(&HttpStats::connections);
      if (*open_connections >= kMaxConnections) {
        count(&HttpStats::refused_busy);
        asio::error_code ignored;
        socket.close(ignored);
      } else {
        std::make_shared<Connection>(*this, std::move(socket))->start();
      }
    }
    accept();
  });
}

void HttpServer::Impl::wake() {
  wake_posted = false;
  for (auto it = streams.begin(); it != streams.end();) {
    if (std::shared_ptr<Connection> c = it->lock()) {
      pump(c);
      ++it;
    } else {
      it = streams.erase(it);
    }
  }
}

// Writes what a stream has not had yet: every ordered message from its place on, and the
// newest of each latest message; at most one write in flight.
void HttpServer::Impl::pump(const std::shared_ptr<Connection>& c) {
  if (c->writing || !c->socket.is_open()) return;
  std::string message;
  std::uint64_t sent = 0;
  {
    std::lock_guard lock(mutex);
    if (!ordered.empty() && c->next_ordered < ordered.front().first) {
      const std::uint64_t missed = ordered.front().first - c->next_ordered;
      counters.ordered_missed += missed;
      message += sse("missed", std::to_string(missed));
      c->next_ordered = ordered.front().first;
    }
    for (const auto& [sequence, text] : ordered) {
      if (sequence < c->next_ordered) continue;
      message += text;
      c->next_ordered = sequence + 1;
      ++sent;
    }
    c->latest_sent.resize(latest.size(), 0);
    for (std::size_t k = 0; k < latest.size(); ++k) {
      if (latest[k].version == c->latest_sent[k]) continue;
      if (c->latest_sent[k] != 0) counters.latest_skipped += latest[k].version - c->latest_sent[k] - 1;
      message += sse(latest[k].name, latest[k].data);
      c->latest_sent[k] = latest[k].version;
      ++sent;
    }
    counters.messages_sent += sent;
  }
  if (message.empty()) return;
  c->out = std::move(message);
  c->writing = true;
  asio::async_write(c->socket, asio::buffer(c->out), [c](const asio::error_code& e, std::size_t) { c->written(e); });
}

HttpServer::HttpServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

HttpServer::~HttpServer() {
  impl_->io.stop();
  if (impl_->thread.joinable()) impl_->thread.join();
}

Result<std::unique_ptr<HttpServer>> HttpServer::open(const ssl::UdpAddress& listen, std::string page, Handler steer) {
  auto impl = std::make_unique<Impl>();
  impl->page = std::move(page);
  impl->steer = std::move(steer);
  asio::error_code e;
  const tcp::endpoint endpoint(asio::ip::address_v4(listen.ipv4), listen.port);
  impl->acceptor.open(endpoint.protocol(), e);
  if (!e) impl->acceptor.set_option(tcp::acceptor::reuse_address(true), e);
  if (!e) impl->acceptor.bind(endpoint, e);
  if (!e) impl->acceptor.listen(16, e);
  if (e) return Error{"live view: cannot serve on " + listen.text() + ": " + e.message()};
  impl->accept();
  Impl* raw = impl.get();
  impl->thread = std::thread([raw] { raw->io.run(); });
  return std::unique_ptr<HttpServer>(new HttpServer(std::move(impl)));
}

std::uint16_t HttpServer::port() const { return impl_->acceptor.local_endpoint().port(); }

void HttpServer::publish_latest(const std::string& name, std::string data) {
  {
    std::lock_guard lock(impl_->mutex);
    auto it = std::find_if(impl_->latest.begin(), impl_->latest.end(), [&](const Impl::Latest& l) { return l.name == name; });
    if (it == impl_->latest.end()) {
      impl_->latest.push_back({name, std::move(data), 1});
    } else {
      ++it->version;
      it->data = std::move(data);
    }
  }
  if (!impl_->wake_posted.exchange(true)) asio::post(impl_->io, [impl = impl_.get()] { impl->wake(); });
}

void HttpServer::publish_ordered(const std::string& name, std::string data) {
  {
    std::lock_guard lock(impl_->mutex);
    impl_->ordered.emplace_back(impl_->next_ordered++, sse(name, data));
    while (impl_->ordered.size() > kKeepOrdered) impl_->ordered.pop_front();
  }
  if (!impl_->wake_posted.exchange(true)) asio::post(impl_->io, [impl = impl_.get()] { impl->wake(); });
}

HttpStats HttpServer::stats() const {
  std::lock_guard lock(impl_->mutex);
  HttpStats s = impl_->counters;
  return s;
}

}  // namespace omni::server::view
