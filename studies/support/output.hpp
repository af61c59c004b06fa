#pragma once
// What every study writes: an aligned table on the terminal, CSV files and gnuplot figures.
// Files are written to a temporary name and renamed, so a failed run leaves no partial file.
#include <array>
#include <cstddef>
#include <filesystem>
#include <iosfwd>
#include <string>
#include <string_view>
#include <vector>

#include <vrquad/raycast/problem/image.hpp>

namespace vrquad::studies {

using Row = std::vector<std::string>;

// Formats a number for tables and CSV: %.*g, with "" for NaN.
std::string num(double v, int digits = 4);
// A message's first line (a failure's summary; the rest is its log).
inline std::string first_line(const std::string& text) { return text.substr(0, text.find('\n')); }
// A renderer's failure in one line: the message's first line, and the line of its log that says
// what crashed where there is one (the VTK adapters: "VTK crashed (signal N)").
inline std::string failure_summary(const std::string& text) {
  const std::size_t crash = text.find("crashed"), first_end = text.find('\n');
  if (crash == std::string::npos || first_end == std::string::npos || crash < first_end) return first_line(text);
  return first_line(text) + ": " + first_line(text.substr(text.rfind('\n', crash) + 1));
}

void print_table(std::ostream& os, const Row& header, const std::vector<Row>& rows);

// Throws std::logic_error, writing nothing, when a row's width is not the header's.
void write_csv(const std::filesystem::path& file, const Row& header, const std::vector<Row>& rows);

// The rows of a CSV file as write_csv writes it (quoted fields may hold commas and ""), header
// first. Throws std::runtime_error when the file cannot be read.
std::vector<Row> read_csv(const std::filesystem::path& file);

// A CSV file's columns, named once. The study that writes the file takes its header from the
// schema, and whoever reads it back (reproduce) finds a column as schema["name"], evaluated when
// compiled: a name that is not one of the columns does not compile. A study may append columns of
// its own after the schema's (mutations: one per test).
template <std::size_t N>
struct CsvSchema {
  std::array<std::string_view, N> columns;
  consteval std::size_t operator[](std::string_view name) const {
    for (std::size_t c = 0; c < N; ++c)
      if (columns[c] == name) return c;
    throw "not a column of this schema";  // reached only when compiling: an error there
  }
  Row header() const { return Row(columns.begin(), columns.end()); }
};
template <class... Name>
consteval auto csv_schema(Name... names) {
  return CsvSchema<sizeof...(Name)>{{std::string_view(names)...}};
}

// The rows below the header of a CSV file whose header begins with `columns`. Throws
// std::runtime_error when the file cannot be read, its header does not begin so, or a row's width
// is not the header's.
std::vector<Row> read_csv(const std::filesystem::path& file, const Row& columns);
template <std::size_t N>
std::vector<Row> read_csv(const std::filesystem::path& file, const CsvSchema<N>& schema) {
  return read_csv(file, schema.header());
}

// A Markdown pipe table; '|' and '*' in cells are escaped.
std::string markdown_table(const Row& header, const std::vector<Row>& rows);

// Writes `text` to `file` atomically.
void write_file(const std::filesystem::path& file, const std::string& text);

struct Series {
  std::string title;
  std::vector<double> x, y;
  std::string style = "linespoints";  // gnuplot "with" clause
};

struct Panel {
  std::string title, xlabel, ylabel;
  bool logx = true, logy = true;
  std::vector<Series> series;
};

// The log-log panel titled `title`, created with these labels on first use.
Panel& panel_for(std::vector<Panel>& panels, const std::string& title, const std::string& xlabel,
                 const std::string& ylabel);

// Draws the panels on a grid with `columns` columns into a PNG by running gnuplot on a script
// (kept beside the PNG as NAME.gp with its data as NAME.dat, so the figure can be redrawn).
// Throws std::runtime_error when gnuplot is missing or fails.
void plot_png(const std::filesystem::path& png, const std::string& title, const std::vector<Panel>& panels,
              int columns, int width = 1600, int height = 1000);

// Images side by side with titles (a contact sheet), RGB scaled by `gain` and clipped to [0, 1].
struct Tile {
  std::string title;
  Image image;
  double gain = 1;
};
void image_sheet_png(const std::filesystem::path& png, const std::string& title, const std::vector<Tile>& tiles,
                     int columns, int tile_pixels = 160);
// |a - b| per colour channel, alpha 1: an error map for a Tile. Images of equal size.
Image difference_image(const Image& a, const Image& b);

}  // namespace vrquad::studies
