#include "output.hpp"

#include <vrquad/quadrature/text.hpp>
#include <vrquad/raycast/io/image_io.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <ostream>
#include <sstream>
#include <stdexcept>

namespace vrquad::studies {

std::string num(double v, int digits) {
  return std::isnan(v) ? "" : to_text(v, digits);
}

void print_table(std::ostream& os, const Row& header, const std::vector<Row>& rows) {
  std::vector<std::size_t> width(header.size());
  for (std::size_t c = 0; c < header.size(); ++c) width[c] = header[c].size();
  for (const auto& r : rows)
    for (std::size_t c = 0; c < r.size() && c < width.size(); ++c) width[c] = std::max(width[c], r[c].size());
  const auto line = [&](const Row& r) {
    for (std::size_t c = 0; c < width.size(); ++c)
      os << std::left << std::setw(static_cast<int>(width[c])) << (c < r.size() ? r[c] : "")
         << (c + 1 < width.size() ? "  " : "\n");
  };
  line(header);
  std::size_t total = 0;
  for (auto w : width) total += w + 2;
  os << std::string(total - 2, '-') << "\n";
  for (const auto& r : rows) line(r);
}

void write_file(const std::filesystem::path& file, const std::string& text) {
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path());
  write_file_atomic(file, text);
}

Panel& panel_for(std::vector<Panel>& panels, const std::string& title, const std::string& xlabel,
                 const std::string& ylabel) {
  for (auto& p : panels)
    if (p.title == title) return p;
  return panels.emplace_back(Panel{title, xlabel, ylabel, true, true, {}});
}

void write_csv(const std::filesystem::path& file, const Row& header, const std::vector<Row>& rows) {
  for (std::size_t r = 0; r < rows.size(); ++r)
    if (rows[r].size() != header.size())
      throw std::logic_error(file.string() + ": row " + std::to_string(r) + " has " + std::to_string(rows[r].size()) +
                             " cells under a header of " + std::to_string(header.size()));
  std::ostringstream os;
  const auto line = [&](const Row& r) {
    for (std::size_t c = 0; c < r.size(); ++c) {
      const bool quote = r[c].find_first_of(",\"\n") != std::string::npos;
      if (quote) {
        os << '"';
        for (char ch : r[c]) os << (ch == '"' ? "\"\"" : std::string(1, ch));
        os << '"';
      } else {
        os << r[c];
      }
      os << (c + 1 < r.size() ? "," : "\n");
    }
  };
  line(header);
  for (const auto& r : rows) line(r);
  write_file(file, os.str());
}

std::vector<Row> read_csv(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error("cannot read " + file.string());
  std::vector<Row> rows;
  for (std::string line; std::getline(in, line);) {
    Row r(1);
    bool quoted = false;
    for (std::size_t i = 0; i < line.size(); ++i) {
      const char c = line[i];
      if (quoted && c == '"' && i + 1 < line.size() && line[i + 1] == '"') r.back() += '"', ++i;
      else if (c == '"') quoted = !quoted;
      else if (c == ',' && !quoted) r.emplace_back();
      else r.back() += c;
    }
    rows.push_back(std::move(r));
  }
  return rows;
}

std::vector<Row> read_csv(const std::filesystem::path& file, const Row& columns) {
  std::vector<Row> rows = read_csv(file);
  const auto named = [](const Row& r) {
    std::string t;
    for (const auto& c : r) t += (t.empty() ? "" : ",") + c;
    return t;
  };
  if (rows.empty() || rows[0].size() < columns.size() || !std::equal(columns.begin(), columns.end(), rows[0].begin()))
    throw std::runtime_error(file.string() + ": the header is \"" + (rows.empty() ? "" : named(rows[0])) +
                             "\", where its schema begins \"" + named(columns) + "\"");
  for (std::size_t r = 1; r < rows.size(); ++r)
    if (rows[r].size() != rows[0].size())
      throw std::runtime_error(file.string() + ": line " + std::to_string(r + 1) + " has " + std::to_string(rows[r].size()) +
                               " cells under a header of " + std::to_string(rows[0].size()));
  rows.erase(rows.begin());
  return rows;
}

std::string markdown_table(const Row& header, const std::vector<Row>& rows) {
  const auto cell = [](const std::string& c) {
    std::string e;
    for (char ch : c) e += (ch == '|' || ch == '*') ? std::string("\\") + ch : std::string(1, ch);
    return " " + e + " |";
  };
  std::string md = "|";
  for (const auto& h : header) md += cell(h);
  md += "\n|";
  for (std::size_t i = 0; i < header.size(); ++i) md += "---|";
  md += "\n";
  for (const auto& r : rows) {
    md += "|";
    for (const auto& c : r) md += cell(c);
    md += "\n";
  }
  return md;
}

namespace {
std::string gp_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) out += (c == '"' || c == '\\') ? std::string("\\") + c : std::string(1, c);
  return out + "\"";
}
// Text for enhanced-mode labels: '_' and '^' would start sub- and superscripts.
std::string label(const std::string& s) {
  std::string out;
  for (char c : s) out += (c == '_' || c == '^') ? std::string("\\") + c : std::string(1, c);
  return gp_string(out);
}

// Runs gnuplot on `gp` in its directory; the script writes PNG.tmp, renamed to `png` on success.
void run_gnuplot(const std::filesystem::path& gp, const std::filesystem::path& png) {
  const std::string cmd = "cd " + gp_string(png.parent_path().empty() ? "." : png.parent_path().string()) +
                          " && gnuplot " + gp_string(gp.filename().string()) + " 2>&1";
  std::FILE* pipe = ::popen(cmd.c_str(), "r");
  if (!pipe) throw std::runtime_error("cannot run gnuplot");
  std::string output;
  char buf[512];
  while (std::fgets(buf, sizeof buf, pipe)) output += buf;
  const int status = ::pclose(pipe);
  if (status != 0)
    throw std::runtime_error("gnuplot failed on " + gp.string() +
                             (output.empty() ? std::string(" (is gnuplot installed? run .ci/setup)") : ": " + output));
  std::filesystem::rename(std::filesystem::path(png.string() + ".tmp"), png);
}
}  // namespace

void plot_png(const std::filesystem::path& png, const std::string& title, const std::vector<Panel>& panels,
              int columns, int width, int height) {
  const auto stem = png.parent_path() / png.stem();
  const auto dat = std::filesystem::path(stem.string() + ".dat");
  const auto gp = std::filesystem::path(stem.string() + ".gp");
  std::ostringstream data, script;
  script << "set terminal pngcairo size " << width << "," << height << " font 'Sans,9'\n"
         << "set output " << gp_string(png.filename().string() + ".tmp") << "\n"
         << "set grid\nset key left top font ',8'\nset format y '10^{%L}'\n";
  const int rows = (static_cast<int>(panels.size()) + columns - 1) / columns;
  script << "set multiplot layout " << rows << "," << columns << " title " << label(title) << "\n";
  int block = 0;
  for (const auto& p : panels) {
    script << "set title " << label(p.title) << "\nset xlabel " << label(p.xlabel) << "\nset ylabel "
           << label(p.ylabel) << "\n"
           << (p.logx ? "set logscale x\nset format x '10^{%L}'\n" : "unset logscale x\nset format x '%g'\n")
           << (p.logy ? "set logscale y\nset format y '10^{%L}'\n" : "unset logscale y\nset format y '%g'\n");
    std::vector<std::string> parts;
    for (const auto& s : p.series) {
      std::size_t written = 0;
      for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
        // Log axes cannot show zero errors (an exact rule at rounding level); leave them out.
        if ((p.logx && !(s.x[i] > 0)) || (p.logy && !(s.y[i] > 0)) || !std::isfinite(s.x[i]) ||
            !std::isfinite(s.y[i]))
          continue;
        data << num(s.x[i], 10) << " " << num(s.y[i], 10) << "\n";
        ++written;
      }
      if (written == 0) data << "nan nan\n";
      data << "\n\n";
      parts.push_back(gp_string(dat.filename().string()) + " index " + std::to_string(block++) +
                      " using 1:2 with " + s.style + " title " + label(s.title));
    }
    script << "plot ";
    for (std::size_t i = 0; i < parts.size(); ++i) script << parts[i] << (i + 1 < parts.size() ? ", \\\n  " : "\n");
    if (parts.empty()) script << "NaN notitle\n";
  }
  script << "unset multiplot\n";
  write_file(dat, data.str());
  write_file(gp, script.str());
  run_gnuplot(gp, png);
}

Image difference_image(const Image& a, const Image& b) {
  if (a.width != b.width || a.height != b.height) throw std::invalid_argument("difference_image: images of different sizes");
  Image d(a.width, a.height);
  for (std::size_t k = 0; k < d.data.size(); ++k) d.data[k] = k % 4 == 3 ? 1 : std::abs(a.data[k] - b.data[k]);
  return d;
}

void image_sheet_png(const std::filesystem::path& png, const std::string& title, const std::vector<Tile>& tiles,
                     int columns, int tile_pixels) {
  const auto stem = png.parent_path() / png.stem();
  const auto dat = std::filesystem::path(stem.string() + ".dat");
  const auto gp = std::filesystem::path(stem.string() + ".gp");
  const int rows = (static_cast<int>(tiles.size()) + columns - 1) / columns;
  // Wide enough for every title: a tile for its own (8 pt, about 5.5 pixels a character at the
  // terminal's 72 dpi, with a margin), the sheet for the sheet's (9 pt, about 6.5). Sized to the
  // tiles alone, a traversal map's legend ran off both edges of a sheet of two.
  std::size_t longest = 0;
  for (const auto& t : tiles) longest = std::max(longest, t.title.size());
  const int tile_width = std::max(tile_pixels, static_cast<int>(5.5 * double(longest)) + 16);
  const int width = std::max(columns * tile_width, static_cast<int>(6.5 * double(title.size())) + 24);
  std::ostringstream data, script;
  script << "set terminal pngcairo size " << width << "," << rows * (tile_pixels + 24) + 40
         << " font 'Sans,9'\nset output " << gp_string(png.filename().string() + ".tmp") << "\n"
         << "unset key\nunset tics\nunset border\nunset colorbox\nset size ratio -1\n"
         << "set multiplot layout " << rows << "," << columns << " title " << label(title) << "\n";
  int block = 0;
  for (const auto& t : tiles) {
    const Image& im = t.image;
    for (std::size_t j = 0; j < im.height; ++j) {
      for (std::size_t i = 0; i < im.width; ++i) {
        data << i << " " << (im.height - 1 - j);  // row 0 is the top
        for (int c = 0; c < 3; ++c) {
          const double v = t.gain * im.at(i, j, c);
          data << " " << std::lround(255 * std::clamp(std::isfinite(v) ? v : 1.0, 0.0, 1.0));
        }
        data << "\n";
      }
    }
    data << "\n\n";
    script << "set title " << label(t.title) << " font ',8'\nplot " << gp_string(dat.filename().string())
           << " index " << block++ << " using 1:2:3:4:5 with rgbimage\n";
  }
  script << "unset multiplot\n";
  write_file(dat, data.str());
  write_file(gp, script.str());
  run_gnuplot(gp, png);
}

}  // namespace vrquad::studies
