// Child processes and the external-renderer protocol (raycast/external/process.hpp, external.hpp).
#include <catch2/catch.hpp>

#include "../support/scratch.hpp"

#include <vrquad/raycast/cast/render.hpp>
#include <vrquad/raycast/external/external.hpp>
#include <vrquad/raycast/external/process.hpp>
#include <vrquad/raycast/io/scene_file.hpp>
#include <vrquad/raycast/verify/verify.hpp>

#include <signal.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

using namespace vrquad;
using Catch::Contains;
using Catch::StartsWith;
namespace fs = std::filesystem;

namespace {
struct Scratch : testing::Scratch {
  Scratch() : testing::Scratch("vrquad_test_external") {}
};

Scene small_scene() {
  Scene s;
  s.width = s.height = 8;
  s.step = 0.25;
  return s;
}
}  // namespace

TEST_CASE("run_process reports exit status, output and a missing program", "[process]") {
  Scratch dir;
  const auto r = run_process({"/bin/sh", "-c", "echo out; echo err >&2; exit 7"}, dir / "o", dir / "e");
  CHECK(r.status == 7);
  CHECK_FALSE(r.timed_out);
  CHECK(file_tail(dir / "o") == "out");
  CHECK(file_tail(dir / "e") == "err");
  const auto missing = run_process({"/nonexistent/renderer"}, dir / "o", dir / "e");
  CHECK(missing.status == 127);
  CHECK_THAT(file_tail(dir / "e"), Contains("cannot run /nonexistent/renderer"));
}

TEST_CASE("run_process kills a command past its timeout, its children too", "[process]") {
  Scratch dir;
  // The shell's background child would keep running, and touch the file, if only the shell
  // were killed.
  const fs::path witness = dir / "survived";
  const auto r = run_process({"/bin/sh", "-c", "(sleep 1; touch '" + witness.string() + "') & sleep 30; echo never"},
                             dir / "o", dir / "e", 0.2);
  CHECK(r.timed_out);
  CHECK(r.status == 128 + 15);
  CHECK(r.seconds < 5);
  CHECK(file_tail(dir / "o").empty());
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  CHECK_FALSE(fs::exists(witness));
}

std::atomic<int> test_sigint_calls{0};
extern "C" void test_sigint_handler(int) { ++test_sigint_calls; }

// Installs test_sigint_handler for SIGINT and puts the caller's back on exit.
struct TestSigint {
  struct sigaction before{};
  TestSigint() {
    struct sigaction mine{};
    mine.sa_handler = test_sigint_handler;
    sigemptyset(&mine.sa_mask);
    ::sigaction(SIGINT, &mine, &before);
    test_sigint_calls = 0;
  }
  ~TestSigint() { ::sigaction(SIGINT, &before, nullptr); }
  static bool installed() {
    struct sigaction now{};
    ::sigaction(SIGINT, nullptr, &now);
    return now.sa_handler == &test_sigint_handler;
  }
};

// /bin/sh -c SCRIPT, waiting (at most 10 s) for `file` to exist before going on.
std::string after_file(const fs::path& file, const std::string& script) {
  return "i=0; while [ ! -e '" + file.string() + "' ] && [ $i -lt 1000 ]; do sleep 0.01; i=$((i+1)); done; " + script;
}

TEST_CASE("run_process on two threads at once leaves the caller's signal handlers as they were", "[process]") {
  // With a timeout each child gets its own group and SIGINT is held meanwhile (process.hpp). The
  // runs overlap with the first ending first (it waits for the second to start): per call, the
  // second would save the first's holding handler as "old" and restore it last, leaving Ctrl-C
  // held for good.
  Scratch dir;
  const TestSigint sigint;
  ProcessResult first, second;
  {
    std::jthread a([&] {
      first = run_process({"/bin/sh", "-c", after_file(dir / "b_started", "exit 0")}, dir / "a.o", dir / "a.e", 30);
    });
    std::jthread b([&] {
      second = run_process({"/bin/sh", "-c", "touch '" + (dir / "b_started").string() + "'; sleep 0.5"}, dir / "b.o",
                           dir / "b.e", 30);
    });
  }
  CHECK(first.status == 0);
  CHECK(second.status == 0);
  CHECK(TestSigint::installed());
  CHECK(test_sigint_calls == 0);
}

TEST_CASE("A signal held while one child runs refuses to start another and is raised once, at the end",
          "[process]") {
  Scratch dir;
  const TestSigint sigint;
  ProcessResult running;
  std::string refused;
  {
    // a's child ignores SIGINT, so its group outlives the held signal by the second run_process
    // grants before SIGKILL: the call below cannot come after a's has ended.
    std::jthread a([&] {
      running = run_process({"/bin/sh", "-c", "trap '' INT; touch '" + (dir / "started").string() + "'; sleep 20"},
                            dir / "a.o", dir / "a.e", 30);
    });
    // Once a's child runs, SIGINT is held (vrquad's handler is installed before the fork).
    for (int i = 0; i < 1000 && !fs::exists(dir / "started"); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    REQUIRE(fs::exists(dir / "started"));
    ::raise(SIGINT);
    try {
      (void)run_process({"/bin/sh", "-c", "exit 0"}, dir / "b.o", dir / "b.e", 30);
    } catch (const std::runtime_error& e) {
      refused = e.what();
    }
  }
  CHECK_THAT(refused, Contains("interrupted by signal 2"));
  CHECK(running.status == 128 + SIGKILL);  // a's group got the held signal, ignored it, and was killed
  CHECK_FALSE(running.timed_out);
  CHECK(running.seconds < 10);
  CHECK(test_sigint_calls == 1);  // raised once, with the caller's handler back in place
  CHECK(TestSigint::installed());
}

TEST_CASE("file_tail keeps the end of a long file from a line start", "[process]") {
  Scratch dir;
  std::string text;
  for (int i = 0; i < 1000; ++i) text += "line " + std::to_string(i) + "\n";
  const auto f = dir.write("long.txt", text);
  const std::string tail = file_tail(f, 100);
  CHECK(tail.size() <= 104);
  CHECK(tail.rfind("...\nline", 0) == 0);
  CHECK(tail.substr(tail.size() - 8) == "line 999");
}

TEST_CASE("An external renderer gets the level's scene and volume and its image is read back", "[external]") {
  Scratch dir;
  const Scene s = small_scene();
  // The "renderer" copies a raw image prepared by vrquad and checks the files it was given.
  write_raw(dir / "expected.raw", render(s));
  const std::string cmd = "test -s {scene} && test -s {volume} && test -d {dir} && cp '" + (dir / "expected.raw").string() +
                          "' {image}";
  const Renderer r = external_renderer({cmd, dir / "work", ImageFormat::raw, 10}, s);
  const Image got = r(s);
  const Image want = render(s);
  REQUIRE(got.width == want.width);
  for (std::size_t n = 0; n < got.data.size(); ++n) CHECK(got.data[n] == static_cast<float>(want.data[n]));
  // The scene file is vrquad's format with the field read from the volume: loading it gives the
  // same image (the 2^3 node grid of s = xyz is the same function).
  const Scene reread = load_scene(dir / "work" / "level_0" / "scene.json");
  REQUIRE(std::holds_alternative<Grid>(reread.field));
  CHECK(std::get<Grid>(reread.field).sizes() == Grid::Sizes{2, 2, 2});
  CHECK(max_difference(render(reread), want, true) < 1e-14);
  CHECK(fs::exists(dir / "work" / "level_0" / "stdout.txt"));
  r(s);
  CHECK(fs::exists(dir / "work" / "level_1" / "scene.json"));  // levels are numbered in call order
}

TEST_CASE("External renderer failures name the reason and the renderer's stderr", "[external]") {
  Scratch dir;
  const Scene s = small_scene();
  const auto fails = [&](const std::string& cmd, double timeout) {
    try {
      external_renderer({cmd, dir / "work", ImageFormat::raw, timeout}, s)(s);
    } catch (const RendererFailure& e) {
      return std::string(e.what());
    }
    return std::string("no failure");
  };
  CHECK_THAT(fails("echo 'cannot open volume' >&2; exit 4 # {image}", 10), Contains("exited with status 4") && Contains("cannot open volume"));
  // Exit status 2 is the protocol's refusal: a RendererFailure of its own type, and only that status.
  const auto refuses = [&](const std::string& cmd) {
    try {
      external_renderer({cmd, dir / "work", ImageFormat::raw, 10}, s)(s);
    } catch (const RendererRefusal& e) {
      return std::string("refused: ") + e.what();
    } catch (const RendererFailure& e) {
      return std::string("failed: ") + e.what();
    }
    return std::string("no failure");
  };
  CHECK_THAT(refuses("echo 'r: refused: no shading' >&2; exit 2 # {image}"),
             StartsWith("refused: ") && Contains("refused the scene (exit status 2)") && Contains("no shading"));
  CHECK_THAT(refuses("exit 3 # {image}"), StartsWith("failed: ") && Contains("exited with status 3"));
  CHECK_THAT(refuses("echo 'usage: r SCENE' >&2; exit 2 # {image}"), StartsWith("failed: ") && Contains("without saying 'refused'"));
  CHECK_THAT(fails("sleep 20 # {image}", 0.3), Contains("ran past the timeout"));
  CHECK_THAT(fails("true {image}", 10), Contains("wrote no image"));
  CHECK_THAT(fails("printf 1234 > {image}", 10), Contains("4 bytes, expected 8 x 8 RGBA float32 = 1024"));
  CHECK_THROWS_WITH(external_renderer({"render {scene}", dir / "w", ImageFormat::raw, 10}, s), Contains("{image}"));
  Scene eq50 = s;
  eq50.field = ZCosXY{};
  CHECK_THROWS_AS(external_renderer({"r {image}", dir / "w", ImageFormat::raw, 10}, eq50), std::invalid_argument);
}

TEST_CASE("verify keeps the levels rendered before a renderer failure and fails the run", "[external][verify]") {
  Scene s = small_scene();
  int calls = 0;
  const Renderer flaky = [&](const Scene& level) {
    if (++calls == 5) throw RendererFailure("level_4: simulated");
    return render(level);
  };
  VerifyOptions o;
  o.levels = 7;
  const VerifyResult v = verify(s, o, flaky);
  CHECK(v.levels.size() == 4);
  CHECK(v.failure == "level_4: simulated");
  CHECK_FALSE(v.refused);
  CHECK_FALSE(v.pass);
  calls = 0;
  const Renderer refusing = [&](const Scene& level) {
    if (++calls == 3) throw RendererRefusal("level_2: simulated refusal");
    return render(level);
  };
  const VerifyResult refused = verify(s, o, refusing);
  CHECK(refused.levels.size() == 2);
  CHECK(refused.refused);
  CHECK_FALSE(refused.pass);
  // The kept levels are fitted exactly as a run of that many levels would fit them.
  o.levels = 4;
  const VerifyResult four = verify(s, o);
  CHECK(v.fit_count == four.fit_count);
  CHECK(v.fit.order == four.fit.order);
  CHECK(v.levels.back().error == four.levels.back().error);
  // Other exceptions are not renderer failures: they propagate.
  const Renderer broken = [](const Scene&) -> Image { throw std::invalid_argument("bad scene"); };
  CHECK_THROWS_AS(verify(s, o, broken), std::invalid_argument);
}
