#pragma once
// A real browser for the tests: Debian's chromium, headless, driven over the Chrome DevTools
// Protocol on a pipe (--remote-debugging-pipe: commands are written to the browser's fd 3, answers
// and events read from its fd 4, each message a JSON text ended by a NUL byte). The tests open a
// page, read what it shows with Runtime.evaluate, and take a screenshot as a person would see it.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace railsan::test {

// The browser the tests use: $RAILSAN_CHROMIUM, else chromium on the PATH (deploy/setup.sh
// installs it); empty when there is none.
inline std::string chromium_path() {
  if (const char* env = std::getenv("RAILSAN_CHROMIUM"); env && *env) return env;
  const char* path = std::getenv("PATH");
  std::string rest = path ? path : "";
  while (!rest.empty()) {
    const std::size_t colon = rest.find(':');
    const std::filesystem::path candidate = std::filesystem::path(rest.substr(0, colon)) / "chromium";
    if (access(candidate.c_str(), X_OK) == 0) return candidate.string();
    rest = colon == std::string::npos ? "" : rest.substr(colon + 1);
  }
  return "";
}

inline std::vector<unsigned char> base64_decode(const std::string& text) {
  std::vector<unsigned char> out;
  unsigned value = 0;
  int bits = 0;
  for (const char c : text) {
    int d = -1;
    if (c >= 'A' && c <= 'Z') d = c - 'A';
    else if (c >= 'a' && c <= 'z') d = c - 'a' + 26;
    else if (c >= '0' && c <= '9') d = c - '0' + 52;
    else if (c == '+') d = 62;
    else if (c == '/') d = 63;
    if (d < 0) continue;  // '=' padding, line breaks
    value = (value << 6) | static_cast<unsigned>(d);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<unsigned char>((value >> bits) & 0xFF));
    }
  }
  return out;
}

class HeadlessChromium {
 public:
  // Starts the browser with its own profile folder (`profile`, which must exist) and a window of
  // the given size. Throws when it cannot start or does not answer.
  HeadlessChromium(const std::filesystem::path& profile, int width, int height, const std::filesystem::path& log) {
    const std::string exe = chromium_path();
    if (exe.empty()) throw std::runtime_error("chromium not found (deploy/setup.sh installs it; or set RAILSAN_CHROMIUM)");
    int to_browser[2], from_browser[2];
    if (pipe2(to_browser, O_CLOEXEC) != 0 || pipe2(from_browser, O_CLOEXEC) != 0) throw std::runtime_error("pipe failed");
    const std::vector<std::string> args{exe, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                                        "--disable-extensions", "--disable-background-networking", "--mute-audio",
                                        "--hide-scrollbars", "--remote-debugging-pipe",
                                        "--user-data-dir=" + profile.string(),
                                        "--window-size=" + std::to_string(width) + "," + std::to_string(height),
                                        "about:blank"};
    pid_ = fork();
    if (pid_ == 0) {
      setpgid(0, 0);  // its renderer and zygote processes go with it when the test ends it
      // fd 3: what the browser reads; fd 4: what it writes. dup2 clears O_CLOEXEC on the copies.
      const int in = fcntl(to_browser[0], F_DUPFD_CLOEXEC, 10), out = fcntl(from_browser[1], F_DUPFD_CLOEXEC, 10);
      dup2(in, 3);
      dup2(out, 4);
      const int logfd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int devnull = ::open("/dev/null", O_RDONLY);
      dup2(devnull, 0);
      dup2(logfd, 1);
      dup2(logfd, 2);
      std::vector<char*> argv;
      for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      execv(exe.c_str(), argv.data());
      _exit(127);
    }
    close(to_browser[0]);
    close(from_browser[1]);
    write_fd_ = to_browser[1];
    read_fd_ = from_browser[0];
    if (pid_ < 0) throw std::runtime_error("fork failed");
  }
  HeadlessChromium(const HeadlessChromium&) = delete;
  HeadlessChromium& operator=(const HeadlessChromium&) = delete;
  ~HeadlessChromium() {
    if (pid_ <= 0) return;
    try {
      send("Browser.close", {}, false);
    } catch (...) {
    }
    close(write_fd_);
    close(read_fd_);
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    int status = 0;
    while (waitpid(pid_, &status, WNOHANG) == 0) {
      if (std::chrono::steady_clock::now() > until) {
        kill(-pid_, SIGKILL);
        waitpid(pid_, &status, 0);
        break;
      }
      usleep(50 * 1000);
    }
    kill(-pid_, SIGKILL);  // any child of the browser still there
  }

  // Opens `url` in a new tab; later calls act on that tab.
  void open(const std::string& url) {
    const auto target = call("Target.createTarget", {{"url", url}}, false);
    const auto attached = call("Target.attachToTarget", {{"targetId", target.at("targetId")}, {"flatten", true}}, false);
    session_ = attached.at("sessionId").get<std::string>();
  }
  // The value of a JavaScript expression in the tab, by value (a string, number or JSON object).
  nlohmann::json evaluate(const std::string& expression) {
    const auto r = call("Runtime.evaluate", {{"expression", expression}, {"returnByValue", true}}, true);
    if (r.contains("exceptionDetails")) throw std::runtime_error("page script failed: " + r["exceptionDetails"].dump());
    return r.at("result").value("value", nlohmann::json());
  }
  // The tab as a PNG, as it is drawn now.
  std::vector<unsigned char> screenshot() {
    const auto r = call("Page.captureScreenshot", {{"format", "png"}}, true);
    return base64_decode(r.at("data").get<std::string>());
  }

 private:
  void send(const std::string& method, const nlohmann::json& params, bool in_tab) {
    nlohmann::json m{{"id", ++last_id_}, {"method", method}, {"params", params.is_null() ? nlohmann::json::object() : params}};
    if (in_tab) m["sessionId"] = session_;
    std::string text = m.dump();
    text.push_back('\0');
    for (std::size_t done = 0; done < text.size();) {
      const ssize_t n = ::write(write_fd_, text.data() + done, text.size() - done);
      if (n <= 0) throw std::runtime_error("the browser stopped reading its pipe");
      done += static_cast<std::size_t>(n);
    }
  }
  // Sends a command and waits (up to 30 s) for its answer; events in between are dropped.
  nlohmann::json call(const std::string& method, const nlohmann::json& params, bool in_tab) {
    send(method, params, in_tab);
    const int id = last_id_;
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    for (;;) {
      for (std::size_t end; (end = buffer_.find('\0')) != std::string::npos;) {
        const auto m = nlohmann::json::parse(buffer_.substr(0, end));
        buffer_.erase(0, end + 1);
        if (m.value("id", -1) != id) continue;
        if (m.contains("error")) throw std::runtime_error(method + " failed: " + m["error"].dump());
        return m.value("result", nlohmann::json::object());
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(until - std::chrono::steady_clock::now());
      if (left.count() <= 0) throw std::runtime_error(method + ": no answer from the browser in 30 s");
      pollfd p{read_fd_, POLLIN, 0};
      if (poll(&p, 1, static_cast<int>(left.count())) <= 0) continue;
      char chunk[65536];
      const ssize_t n = ::read(read_fd_, chunk, sizeof chunk);
      if (n <= 0) throw std::runtime_error(method + ": the browser closed its pipe");
      buffer_.append(chunk, static_cast<std::size_t>(n));
    }
  }

  pid_t pid_ = -1;
  int write_fd_ = -1, read_fd_ = -1;
  int last_id_ = 0;
  std::string session_;
  std::string buffer_;
};

}  // namespace railsan::test
