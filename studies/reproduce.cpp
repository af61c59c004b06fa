// vrquad reproduce: every study of the paper in one run, and one report of it.
//
// Each study runs as its own process (this executable with the study's subcommand), so a study
// that fails or crashes is reported and the others still run; its terminal output goes to
// DIR/STUDY.log and its files to DIR/STUDY/. The report (DIR/report.md and the standalone
// DIR/report.html) puts the machine and the run times first, then one line per expectation read
// back from the studies' CSV files (met or missed), then each study's own section.
//
// Launched by MPI (mpirun -n N vrquad reproduce ...), the studies are shared out over the ranks
// (schedule below); each rank runs its studies as above, into a scratch folder of its own except
// on rank 0, and sends their files to rank 0, which writes them into DIR and writes the report. A
// study runs exactly as in one process, so its numbers are the same to the bit; only times differ.
#include "reproduce.hpp"

#include <sys/ioctl.h>
#include <sys/utsname.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <vrquad/raycast/external/process.hpp>

#include "mutations.hpp"
#include "refinement.hpp"
#include "stability.hpp"
#include "support/output.hpp"
#include "support/ranks.hpp"
#include "support/report.hpp"
#include "table1.hpp"
#include "shading.hpp"
#include "tets.hpp"
#include "tets_class2.hpp"
#include "certify.hpp"
#include "vtk.hpp"

namespace vrquad::studies {
namespace {

namespace fs = std::filesystem;

using Options = ReproduceOptions;

struct Stage {
  std::string study, what;
  double seconds_full = 1, seconds_quick = 1;  // its usual run time, for the schedule only
  std::vector<std::string> flags{};            // after the study's name: certify runs as the report card
  int status = -1;
  double seconds = 0;
};

std::string read_text(const fs::path& f) {
  std::ifstream in(f);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string last_line(const fs::path& log) {
  const std::string text = file_tail(log, 400);
  const auto at = text.find_last_of('\n');
  const std::string line = at == std::string::npos ? text : text.substr(at + 1);
  return line.size() > 70 ? line.substr(0, 70) : line;
}

// Columns of the terminal, for a progress line that does not wrap.
std::size_t terminal_width() {
  winsize w{};
  return ::ioctl(STDOUT_FILENO, TIOCGWINSZ, &w) == 0 && w.ws_col > 20 ? w.ws_col : 80;
}

// Runs `vrquad STUDY [--quick] --out DIR/STUDY`, output to DIR/STUDY.log, with a progress line
// headed `head` on a terminal when `progress`; the last line names the log where it will be,
// under `out`. The study's folder is emptied first, so a study that fails leaves nothing of an
// earlier run.
void run_stage(Stage& s, const fs::path& dir, const fs::path& out, bool quick, const std::string& head, bool progress) {
  const fs::path log = dir / (s.study + ".log");
  fs::remove_all(dir / s.study);
  std::vector<std::string> args{"/proc/self/exe", s.study, "--out", (dir / s.study).string()};
  args.insert(args.end(), s.flags.begin(), s.flags.end());
  if (quick) args.push_back("--quick");
  const bool tty = progress && ::isatty(STDOUT_FILENO);
  std::cout.flush();  // the child would inherit, and print again, anything still buffered
  const ProcessResult r = run_process(args, log, log, 0, [&](double seconds) {
    if (!tty) return;
    std::string line = head + " " + std::to_string(int(seconds)) + " s: " + last_line(log);
    line.resize(std::min(line.size(), terminal_width() - 1));
    std::cout << "\r\033[K" << line << std::flush;
  });
  s.seconds = r.seconds;
  s.status = r.status;
  const std::string verdict = s.status == 0 ? "every expectation met" : s.status == 1 ? "an expectation MISSED" : "FAILED to run";
  std::cout << (tty ? "\r\033[K" : "") << head << " (" << s.what << "): " << verdict << " (" << num(s.seconds, 3) << " s, log "
            << (out / (s.study + ".log")).string() << ")\n" << std::flush;
}

// Which rank runs each stage: the longest first, each to the rank with the least time so far (the
// lowest such rank on a tie), so that every rank computes the same schedule alone.
std::vector<int> schedule(const std::vector<Stage>& stages, int ranks, bool quick) {
  const auto weight = [&](const Stage& s) { return quick ? s.seconds_quick : s.seconds_full; };
  std::vector<std::size_t> order(stages.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return weight(stages[a]) > weight(stages[b]); });
  std::vector<double> load(std::size_t(ranks), 0);
  std::vector<int> owner(stages.size());
  for (std::size_t i : order) {
    const auto least = std::min_element(load.begin(), load.end());
    owner[i] = int(least - load.begin());
    *least += weight(stages[i]);
  }
  return owner;
}

// A rank's stages for rank 0: per stage its name, status, seconds and files (DIR/STUDY.log and
// everything under DIR/STUDY, paths relative to DIR).
std::string pack_stages(const std::vector<Stage>& stages, const std::vector<int>& owner, int rank, const fs::path& dir) {
  std::string out;
  for (std::size_t i = 0; i < stages.size(); ++i) {
    if (owner[i] != rank) continue;
    const Stage& s = stages[i];
    std::vector<fs::path> files{dir / (s.study + ".log")};
    if (fs::exists(dir / s.study))
      for (const auto& e : fs::recursive_directory_iterator(dir / s.study))
        if (e.is_regular_file()) files.push_back(e.path());
    char seconds[32];
    std::snprintf(seconds, sizeof seconds, "%.17g", s.seconds);
    for (const std::string& field : {s.study, std::to_string(s.status), std::string(seconds), std::to_string(files.size())})
      pack(out, field);
    for (const auto& f : files) {
      pack(out, fs::relative(f, dir).string());
      pack(out, read_text(f));
    }
  }
  return out;
}

// Rank 0 writes another rank's stages into DIR and takes their status and time.
void unpack_stages(const std::string& message, std::vector<Stage>& stages, const fs::path& dir) {
  for (std::size_t at = 0; at < message.size();) {
    const std::string study = unpack(message, at);
    const auto s = std::find_if(stages.begin(), stages.end(), [&](const Stage& x) { return x.study == study; });
    if (s == stages.end()) throw std::runtime_error("a rank sent results of an unknown study '" + study + "'");
    s->status = std::stoi(unpack(message, at));
    s->seconds = std::stod(unpack(message, at));
    fs::remove_all(dir / study);
    for (std::size_t n = std::stoul(unpack(message, at)); n > 0; --n) {
      const fs::path file = dir / unpack(message, at);
      fs::create_directories(file.parent_path());
      write_file(file, unpack(message, at));
    }
  }
}

std::string machine() {
  std::string cpu;
  std::ifstream info("/proc/cpuinfo");
  for (std::string line; std::getline(info, line);)
    if (line.rfind("model name", 0) == 0) {
      cpu = line.substr(line.find(':') + 2);
      break;
    }
  utsname u{};
  ::uname(&u);
  std::ostringstream s;
  s << cpu << ", " << std::thread::hardware_concurrency() << " hardware threads; " << u.sysname << " " << u.release
    << " " << u.machine << "; compiled by g++ " << __VERSION__;
  return s.str();
}

// Each study's section: headings one level down, image paths relative to the report.
std::string section_of(const std::string& study, const fs::path& dir) {
  const fs::path md = dir / study / (study + ".md");
  if (!fs::exists(md)) return "## " + study + "\n\nThe study wrote no report (see " + study + ".log).\n";
  std::istringstream in(read_text(md));
  std::string out, line;
  while (std::getline(in, line)) {
    if (line.starts_with('#')) line.insert(0, "#");
    // ![alt](path), alt without ']' and path non-empty without ')': the path gets the study's folder.
    for (std::size_t at = line.find("!["); at != std::string::npos; at = line.find("![", at + 2)) {
      const std::size_t close = line.find(']', at + 2);
      if (close == std::string::npos) break;
      const std::size_t end = line.find(')', close);
      if (line.compare(close, 2, "](") != 0 || end == std::string::npos || end == close + 2) continue;
      line.insert(close + 2, study + "/");
    }
    out += line + "\n";
  }
  return out;
}

std::string met(bool ok) { return ok ? "met" : "**MISSED**"; }

// The expectations' lines, one function per CSV, each reading its file through the schema the
// study wrote it with (the study's header).
using Lines = std::vector<std::string>;

void table1_lines(const fs::path& file, Lines& out) {
  constexpr auto& c = table1_csv;
  for (const Row& r : read_csv(file, c))
    out.push_back(met(r[c["pass"]] == "true") + ": Table 1, " + r[c["inner"]] + " x " + r[c["outer"]] + " (" +
                  r[c["transmittance"]] + "): expected k " + r[c["expected_order"]] + ", observed " +
                  (r[c["observed_order"]].empty() ? "exact" : r[c["observed_order"]]) +
                  (r[c["paper_order"]].empty() ? "" : " (paper " + r[c["paper_order"]] + ")"));
}

void refinement_lines(const fs::path& file, Lines& out) {
  constexpr auto& c = refinement_csv;
  for (const Row& r : read_csv(file, c))
    out.push_back(met(r[c["pass"]] == "true") + ": Fig. 7 " + r[c["refine"]] + " refinement, " + r[c["projection"]] +
                  ", " + r[c["scene"]] + ", " + r[c["inner"]] + " x " + r[c["outer"]] + ": expected k " +
                  r[c["expected_order"]] + ", observed " + r[c["observed_order"]]);
}

void mutation_lines(const fs::path& file, Lines& out) {
  constexpr auto& c = mutations_csv;
  for (const Row& r : read_csv(file, c)) {
    const std::string& id = r[c["defect"]];
    if (id == "ok" || id == "render")
      out.push_back(met(r[c["detected"]].empty() && r[c["detected_paper_protocol"]].empty()) + ": Table 3, " +
                    r[c["name"]] + " passes every test of both protocols (no false alarm)");
    else
      out.push_back(met(r[c["detected"]] == "yes") + (id.starts_with("SH") ? ": mutations, shading defect " : ": Table 3, defect ") + id +
                    " (" + r[c["name"]] + ") detected" +
                    (r[c["detected_by"]].empty() ? "" : " by " + r[c["detected_by"]]));
  }
}

void mesh_mutation_lines(const fs::path& file, Lines& out) {
  constexpr auto& c = mesh_mutations_csv;
  for (const Row& r : read_csv(file, c)) {
    const std::string& id = r[c["defect"]];
    if (id == "walk") out.push_back(met(r[c["detected"]].empty()) + ": mutations, the mesh's own walk passes every test of the mesh protocol");
    else
      out.push_back(met(r[c["detected"]] == "yes") + ": mutations, mesh defect " + id + " (" + r[c["name"]] + ") detected" +
                    (r[c["detected_by"]].empty() ? "" : " by " + r[c["detected_by"]]));
  }
}

void stability_order_lines(const fs::path& file, Lines& out) {
  constexpr auto& c = stability_orders_csv;
  for (const Row& r : read_csv(file, c))
    if (r[c["verdict"]] != "-")
      out.push_back(met(r[c["verdict"]] == "met") + ": stability, " + r[c["case"]] + ": expected k " +
                    r[c["expected_order"]] + " before the floor, observed " + r[c["observed_order"]]);
}

void stability_lines(const fs::path& file, Lines& out) {
  constexpr auto& c = stability_csv;
  for (const Row& r : read_csv(file, c))
    out.push_back(met(r[c["stable"]] == "yes") + ": stability, " + r[c["case"]] + ", " + r[c["precision"]] + " " +
                  r[c["summation"]] + " sums, " + r[c["transmittance"]] + " transmittance: stable (floor " +
                  r[c["min_error"]] + " at d = " + r[c["step_at_min"]] + ")");
}

void stability_kernel_lines(const fs::path& file, Lines& out) {
  constexpr auto& c = stability_kernel_csv;
  for (const auto& r : read_csv(file, c))
    out.push_back(met(r[c["verdict"]] == "met") + ": stability, the packet kernel in " + r[c["precision"]] + ", " + r[c["rule"]] +
                  " " + r[c["projection"]] + ": expected k " + r[c["expected_order"]] + " before the floor, observed " +
                  r[c["observed_order"]] + "; float within the rounding bound of double: " + r[c["float_within_bound"]]);
}

// VTK's mappers are the subjects of the verification: their orders are findings, listed but not
// counted; vrquad's runs beside them are controls and are expectations like any other.
void vtk_lines(const fs::path& file, Lines& out) {
  constexpr auto& c = vtk_csv;
  for (const Row& r : read_csv(file, c)) {
    const std::string what = r[c["refine"]] + " refinement, " + r[c["projection"]] + ", " + r[c["field"]] +
                             ": expected k " + r[c["expected_order"]] + ", observed " +
                             (r[c["observed_order"]].empty() ? "-" : r[c["observed_order"]]) +
                             (r[c["failure"]].empty() ? "" : " (" + r[c["failure"]] + ")");
    if (r[c["role"]] == "control")
      out.push_back(met(r[c["pass"]] == "true") + ": VTK study control, vrquad " + what);
    else
      out.push_back("finding (" + std::string(r[c["pass"]] == "true" ? "as expected" : "not as expected") + "): VTK " +
                    (r[c["renderer"]] == "fp" ? "vtkFixedPointVolumeRayCastMapper" : "vtkGPUVolumeRayCastMapper") + " " + what);
  }
}

// The shading study's controls are expectations; its observations (bounded, not fixed, by the
// theory) and VTK's shaded runs are listed, not counted.
void shading_lines(const fs::path& file, Lines& out) {
  constexpr auto& c = shading_csv;
  for (const Row& r : read_csv(file, c)) {
    const std::string what = r[c["refine"]] + " refinement, " + r[c["projection"]] + ", " + r[c["scene"]] + ", " +
                             r[c["estimator"]] + " gradient" + (r[c["renderer"]] == "vrquad" ? ", " + r[c["rules"]] : "") +
                             ": expected k " + r[c["expected_order"]] + ", observed " +
                             (r[c["observed_order"]].empty() ? "-" : r[c["observed_order"]]) +
                             (r[c["failure"]].empty() ? "" : " (" + r[c["failure"]] + ")");
    const std::string role = r[c["role"]];
    const bool as_expected = r[c["pass"]] == "true";
    if (role == "control") out.push_back(met(as_expected) + ": shading, vrquad " + what);
    else if (role == "observation")
      out.push_back("observation (" + std::string(as_expected ? "within" : "outside") + " the tolerance, not counted): shading, vrquad " + what);
    else
      out.push_back("finding (" + std::string(as_expected ? "as expected" : "not as expected") + "): shading, VTK " +
                    (r[c["renderer"]] == "fp" ? "vtkFixedPointVolumeRayCastMapper" : "vtkGPUVolumeRayCastMapper") + " " + what);
  }
}

// The tetrahedral study's controls (vrquad's segment rules) are expectations; another renderer's
// rows, findings.
void tets_lines(const fs::path& file, Lines& out) {
  constexpr auto& c = tets_csv;
  for (const Row& r : read_csv(file, c)) {
    const std::string what = r[c["refine"]] + " refinement, " + r[c["projection"]] + ", " + r[c["mesh"]] + ", " + r[c["integrator"]] +
                             ": expected " + r[c["expected_order"]] + ", observed " + r[c["observed_order"]] +
                             (r[c["failure"]].empty() ? "" : " (" + r[c["failure"]] + ")");
    if (r[c["role"]] == "control") out.push_back(met(r[c["pass"]] == "true") + ": tets, vrquad " + what);
    else
      out.push_back("finding (" + std::string(r[c["pass"]] == "true" ? "as expected" : "not as expected") + "): tets, " +
                    r[c["renderer"]] + " " + what);
  }
}

// Projected tetrahedra's class 2: vrquad's model of the thick vertex against the known solution
// is an expectation; which model VTK's image follows is a finding.
void tets_class2_lines(const fs::path& file, Lines& out) {
  constexpr auto& c = tets_class2_csv;
  for (const Row& r : read_csv(file, c)) {
    out.push_back(met(r[c["control_pass"]] == "true") + ": tets, vrquad's model of projected tetrahedra's class-2 thick vertex (as "
                  "published) within " + r[c["control_bound"]] + " of the known solution (" + r[c["model_published"]] + " against " +
                  r[c["exact"]] + ")");
    if (!r[c["failure"]].empty()) continue;
    const bool published = std::stod(r[c["max_diff_published"]]) <= std::stod(r[c["control_bound"]]);
    out.push_back("finding (" + std::string(published ? "as expected" : "not as expected") +
                  "): tets, vtk projected, class 2: the image differs from the published thick vertex by up to " +
                  r[c["max_diff_published"]] + " and from the source's (alpha for beta on the back edge) by up to " +
                  r[c["max_diff_alpha_for_beta"]] + "; at the thick vertex " + r[c["vtk"]] + " against the exact " + r[c["exact"]]);
  }
}

// The report card: the controls' tests are expectations (vrquad's and the independent numpy
// caster's: each must certify clean); the other renderers' are findings.
void certify_lines(const fs::path& file, Lines& out) {
  constexpr auto& c = report_card_csv;
  for (const Row& r : read_csv(file, c)) {
    const std::string what = r[c["test"]] + ": expected " + r[c["expected_order"]] + ", observed " + r[c["observed_order"]] +
                             (r[c["failure"]].empty() ? "" : " (" + r[c["failure"]] + ")");
    if (card_control(r[c["renderer"]]))
      out.push_back(met(r[c["pass"]] == "true") + ": certify, " + r[c["renderer"]] + " " + what);
    else
      out.push_back("finding (" + std::string(r[c["pass"]] == "true" ? "as expected" : "not as expected") + "): certify, " +
                    r[c["renderer"]] + " " + what);
  }
}

// One line per expectation, read back from what the studies that ran to a verdict wrote. A CSV
// that cannot be read, or does not match its schema, is one MISSED line saying why.
Lines expectations(const fs::path& dir, const std::vector<Stage>& stages) {
  const struct {
    const char *study, *file;
    void (*lines)(const fs::path&, Lines&);
  } sources[] = {{"table1", "table1.csv", table1_lines},       {"refinement", "refinement.csv", refinement_lines},
                 {"mutations", "mutations.csv", mutation_lines},
                 {"mutations", "mutations_mesh.csv", mesh_mutation_lines}, {"stability", "stability_orders.csv", stability_order_lines},
                 {"stability", "stability.csv", stability_lines}, {"stability", "stability_kernel.csv", stability_kernel_lines},
                 {"vtk", "vtk.csv", vtk_lines},
                 {"shading", "shading.csv", shading_lines}, {"tets", "tets.csv", tets_lines},
                 {"tets", "tets_class2.csv", tets_class2_lines},
                 {"certify", "report_card.csv", certify_lines}};
  Lines out;
  for (const auto& source : sources)
    for (const auto& s : stages)
      if (s.study == source.study && (s.status == 0 || s.status == 1) && fs::exists(dir / source.study / source.file)) try {
          source.lines(dir / source.study / source.file, out);
        } catch (const std::exception& e) {
          out.push_back(std::string("**MISSED**: ") + source.file + " could not be read back: " + e.what());
        }
  return out;
}

// The studies in the paper's order, less those --skip names.
std::vector<Stage> stages_to_run(const Options& o) {
  // The run times only share the studies out over MPI ranks (schedule): those of one run, full and
  // --quick, on a 2-core AVX-512 machine: the full ones from a run of 2026-12-25 (622 s in all),
  // but the bench's, from its runs since it times the two projections at once; the quick ones from
  // earlier runs (106 s in all; shading's from the first run with it; certify's from a run alone
  // with the browser renderers, 110 s; the bench's from before it timed the projections at once).
  // Wrong ones make a run over ranks slower, no result different.
  std::vector<Stage> stages{{"table1", "Table 1: inner x outer rules, cost of accuracy on one ray", 60, 15},
                            {"refinement", "Fig. 7: step, grid and pixel refinement; rule pairs; cost per image", 98, 15},
                            {"mutations", "Table 3: defects injected and detected", 18, 10},
                            {"stability", "Hard cases: precision floors, stability per precision and policy", 63, 5},
                            {"vtk", "Section 6.3 for VTK 9.1: its volume mappers verified, traversal, speed", 53, 55},
                            {"shading", "The shaded VRI: gradient estimators, lighting, VTK's ShadeOn", 28, 36},
                            {"tets", "Tetrahedral meshes: vrquad's segment rules under step, mesh and pixel refinement; VTK's unstructured mappers", 20, 15},
                            {"certify", "The report card: vrquad, VTK, yt, vispy, vtk.js, NiiVue certified by one battery, and their speed", 207, 110, {"--all"}},
                            {"bench", "What each composition costs per sample, vectorized and one ray at a time", 43, 6}};
  for (const auto& name : o.skip) {
    const auto at = std::find_if(stages.begin(), stages.end(), [&](const Stage& s) { return s.study == name; });
    if (at == stages.end()) throw std::invalid_argument("--skip: no study '" + name + "'");
    stages.erase(at);
  }
  return stages;
}

// The report's head: when, where, how long, and each study's verdict.
std::string report_head(const Options& o, const std::vector<Stage>& stages, double total, int ranks) {
  const std::time_t now = std::time(nullptr);
  char date[64];
  std::strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  std::string md = "# vrquad: Etiene et al., *Verifying Volume Rendering Using Discretization Error Analysis*, reproduced\n\n";
  md += "- Date: " + std::string(date) + (o.quick ? " (`--quick`: smaller sizes and fewer levels)" : "") + "\n";
  md += "- Machine: " + machine() + "\n";
  md += "- Run time: " + num(total, 4) + " s in all\n";
  if (ranks > 1)
    md += "- Over " + std::to_string(ranks) + " MPI ranks: each study ran on one of them, its seconds measured there while the "
          "others ran (rank 0's machine is the one above)\n";
  for (const auto& name : o.skip) md += "- Left out (`--skip`): " + name + "\n";
  md += "\n| study | what | verdict | seconds |\n|---|---|---|---|\n";
  for (const auto& s : stages)
    md += "| " + s.study + " | " + s.what + " | " +
          (s.status == 0 ? "every expectation met" : s.status == 1 ? "**an expectation MISSED**" : "**failed to run** (see " + s.study + ".log)") +
          " | " + num(s.seconds, 4) + " |\n";
  return md;
}

// Every expectation's line, and the counts of those met and of the findings (about VTK, and the
// shading study's observations), which are listed and not counted.
struct Tally {
  std::vector<std::string> lines;
  std::size_t expected = 0, missed = 0, findings = 0;
};
Tally tally(const Options& o, const std::vector<Stage>& stages) {
  Tally t;
  t.lines = expectations(o.out, stages);
  for (const auto& s : stages)
    if (s.status != 0 && s.status != 1) t.lines.push_back("**MISSED**: " + s.study + " did not run to the end (see " + s.study + ".log)");
  for (const auto& l : t.lines)
    t.missed += l.rfind("**MISSED**", 0) == 0, t.findings += l.rfind("finding", 0) == 0 || l.rfind("observation", 0) == 0;
  t.expected = t.lines.size() - t.findings;
  return t;
}

int run(const Options& o) {
  const auto t0 = std::chrono::steady_clock::now();
  const Ranks& ranks = Ranks::world();
  std::vector<Stage> stages = stages_to_run(o);
  const std::vector<int> owner = schedule(stages, ranks.size(), o.quick);
  // Rank 0 writes into DIR; another rank into a scratch folder of its own, sent to rank 0 after.
  const fs::path dir = ranks.rank() == 0 ? o.out
                                         : fs::temp_directory_path() / ("vrquad-reproduce-rank" + std::to_string(ranks.rank()) +
                                                                        "-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  if (ranks.rank() == 0)
    std::cout << "vrquad reproduce" << (o.quick ? " --quick" : "") << ": " << stages.size() << " studies into "
              << o.out.string() << (ranks.distributed() ? " over " + std::to_string(ranks.size()) + " MPI ranks" : "") << "\n";
  const std::string rank_label = ranks.distributed() ? "rank " + std::to_string(ranks.rank()) + " " : "";
  for (std::size_t i = 0; i < stages.size(); ++i)
    if (owner[i] == ranks.rank())
      // Ranks share one terminal (mpirun gives each a pseudo-terminal): their progress lines would
      // overwrite one another, so only a lone process draws one.
      run_stage(stages[i], dir, o.out, o.quick, rank_label + "[" + std::to_string(i + 1) + "/" + std::to_string(stages.size()) + "] " + stages[i].study,
                !ranks.distributed());
  if (ranks.distributed()) {
    if (ranks.rank() != 0) {
      ranks.send_to_root(pack_stages(stages, owner, ranks.rank(), dir));
      fs::remove_all(dir);
      return ranks.broadcast(0);
    }
    for (int r = 1; r < ranks.size(); ++r) unpack_stages(ranks.receive_from(r), stages, o.out);
  }
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const bool ok = std::all_of(stages.begin(), stages.end(), [](const Stage& s) { return s.status == 0; });
  const Tally t = tally(o, stages);
  std::string md = report_head(o, stages, total, ranks.size());
  md += "\n" + std::to_string(t.expected - t.missed) + " of " + std::to_string(t.expected) +
        " expectations met, and " + std::to_string(t.findings) + " findings (about VTK and the report card's renderers, and observations); each is listed under [Every "
        "expectation](#every-expectation) at the end. The sections follow the paper: Table 1 (section 5, the inner and "
        "outer rules), Fig. 7 (section 6, refinement of step, grid and pixel size, here for vrquad's renderer), Table 3 "
        "(section 7.1, the mutation study), then vrquad's own stability study of the hard cases, and section 6.3's "
        "verification of VTK, here VTK 9.1 through the external-renderer protocol; then the shaded VRI, which the paper "
        "left to future work (section 9), verified for vrquad's gradient estimators and for VTK's ShadeOn; then unstructured "
        "tetrahedral meshes, the paper's other future work, for vrquad's segment rules; then the report "
        "card, where one battery certifies vrquad, VTK's mappers, yt and vispy alike; last, what each "
        "composition costs per sample on the kernel render() runs.\n";
  for (const auto& s : stages) md += "\n" + section_of(s.study, o.out);
  md += "\n## Every expectation\n\n";
  for (const auto& l : t.lines) md += "- " + l + "\n";
  write_file(o.out / "report.md", md);
  write_file(o.out / "report.html", markdown_to_html(md, o.out, "vrquad: the paper reproduced"));
  std::cout << (ok ? "Every expectation met" : "Some expectations were MISSED or a study failed") << " (" << t.expected - t.missed
            << " of " << t.expected << " met, " << t.findings << " findings (VTK, the report card, observations), " << num(total, 4) << " s). Wrote " << (o.out / "report.md").string()
            << " and report.html\n";
  return ranks.broadcast(ok ? 0 : 1);
}

}  // namespace

// A rank that fails would leave the others waiting for its message or its broadcast: it ends them all.
int run_reproduce(const ReproduceOptions& o) {
  const Ranks& ranks = Ranks::world();
  if (!ranks.distributed()) return run(o);
  try {
    return run(o);
  } catch (const std::exception& e) {
    std::cerr << "vrquad reproduce, rank " << ranks.rank() << ": " << e.what() << "\n";
    ranks.abort(2);
  }
}

}  // namespace vrquad::studies
