#include "report.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdint>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <vector>

namespace vrquad::studies {

namespace fs = std::filesystem;

std::string base64(std::string_view bytes) {
  static constexpr char digits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::size_t n = std::min<std::size_t>(3, bytes.size() - i);
    std::uint32_t v = 0;
    for (std::size_t j = 0; j < 3; ++j) v = v << 8 | (j < n ? static_cast<unsigned char>(bytes[i + j]) : 0u);
    // n input bytes fill n + 1 output digits; the rest of the group of four is padding.
    for (std::size_t j = 0; j < 4; ++j) out += j <= n ? digits[v >> (18 - 6 * j) & 63] : '=';
  }
  return out;
}

namespace {

constexpr auto npos = std::string_view::npos;

bool is_alnum(char c) { return std::isalnum(static_cast<unsigned char>(c)) != 0; }
bool is_space(char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; }

std::string_view trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t");
  return b == npos ? std::string_view{} : s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

std::string escape(std::string_view s) {
  std::string out;
  for (char c : s)
    out += c == '&' ? "&amp;" : c == '<' ? "&lt;" : c == '>' ? "&gt;" : c == '"' ? "&quot;" : std::string(1, c);
  return out;
}

// The index just past the bracket matching s[open], counting nesting so that link text with
// brackets and URLs with parentheses (Wikipedia) survive; npos when unmatched.
std::size_t match(std::string_view s, std::size_t open, char l, char r) {
  int depth = 0;
  for (std::size_t j = open; j < s.size(); ++j)
    if (s[j] == l) ++depth;
    else if (s[j] == r && --depth == 0) return j + 1;
  return npos;
}

// Parses "[text](target)" starting at s[i] == '['; returns the index past it, or npos.
std::size_t parse_link(std::string_view s, std::size_t i, std::string_view& text, std::string_view& target) {
  const auto mid = match(s, i, '[', ']');
  if (mid == npos || mid >= s.size() || s[mid] != '(') return npos;
  const auto end = match(s, mid, '(', ')');
  if (end == npos) return npos;
  text = s.substr(i + 1, mid - i - 2);
  target = trim(s.substr(mid + 1, end - mid - 2));
  return end;
}

std::string mime(const fs::path& file) {
  std::string ext = file.extension().string();
  for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".jpg" || ext == ".jpeg") return "image/jpeg";
  if (ext == ".svg") return "image/svg+xml";
  if (ext == ".gif") return "image/gif";
  return "image/png";
}

std::string image(std::string_view alt, std::string_view src, const fs::path& base, bool block) {
  const auto file = base / fs::path(std::string(src));
  std::error_code ec;
  std::ifstream in(file, std::ios::binary);
  std::ostringstream bytes;
  // An empty file is no image either: streaming an empty rdbuf sets failbit.
  if (src.empty() || !fs::is_regular_file(file, ec) || !(bytes << in.rdbuf())) {
    const auto note = "[missing image: " + escape(src) + "]";
    return block ? "<p class=\"missing\">" + note + "</p>\n" : "<span class=\"missing\">" + note + "</span>";
  }
  const auto img =
      "<img src=\"data:" + mime(file) + ";base64," + base64(bytes.str()) + "\" alt=\"" + escape(alt) + "\">";
  if (!block) return img;
  return "<figure>" + img + (alt.empty() ? "" : "<figcaption>" + escape(alt) + "</figcaption>") + "</figure>\n";
}

// The closer of an emphasis opened before `from`. It must hug its text, and a single '*' must not
// touch another '*' or a letter after it, so "2*3*4", "a * b" and "**x**" are not read as italics.
std::size_t find_closer(std::string_view s, std::size_t from, std::string_view delim) {
  for (auto j = s.find(delim, from); j != npos; j = s.find(delim, j + 1)) {
    const auto after = j + delim.size();
    if (is_space(s[j - 1])) continue;
    if (delim.size() == 1 && (s[j - 1] == '*' || (after < s.size() && (s[after] == '*' || is_alnum(s[after])))))
      continue;
    return j;
  }
  return npos;
}

std::string inline_html(std::string_view s, const fs::path& base) {
  std::string out;
  std::string_view text, target;
  for (std::size_t i = 0, end = 0; i < s.size();) {
    const char c = s[i], next = i + 1 < s.size() ? s[i + 1] : '\0';
    const auto ticks = std::min(s.find_first_not_of('`', i), s.size()) - i;
    if (c == '\\' && std::ispunct(static_cast<unsigned char>(next))) {
      out += escape(s.substr(i + 1, 1));
      i += 2;
    } else if (ticks > 0 && (end = s.find(std::string(ticks, '`'), i + ticks)) != npos) {
      auto code = s.substr(i + ticks, end - i - ticks);
      // One space on each side lets a code span start or end with a backtick: `` `x` ``.
      if (code.size() >= 2 && code.front() == ' ' && code.back() == ' ') code = code.substr(1, code.size() - 2);
      out += "<code>" + escape(code) + "</code>";
      i = end + ticks;
    } else if (ticks > 0) {  // an unmatched run stays text whole, so its tail cannot open a span
      out += s.substr(i, ticks);
      i += ticks;
    } else if (c == '!' && next == '[' && (end = parse_link(s, i + 1, text, target)) != npos) {
      out += image(text, target, base, false);
      i = end;
    } else if (c == '[' && (end = parse_link(s, i, text, target)) != npos) {
      out += "<a href=\"" + escape(target) + "\">" + inline_html(text, base) + "</a>";
      i = end;
    } else if (c == '*' && next == '*') {
      end = i + 2 < s.size() && !is_space(s[i + 2]) ? find_closer(s, i + 3, "**") : npos;
      // Unpaired, both stars stay text, so the second cannot open an italic.
      out += end == npos ? "**" : "<strong>" + inline_html(s.substr(i + 2, end - i - 2), base) + "</strong>";
      i = end == npos ? i + 2 : end + 2;
    } else if (c == '*' && (i == 0 || !is_alnum(s[i - 1])) && next != '\0' && !is_space(next) &&
               (end = find_closer(s, i + 2, "*")) != npos) {
      out += "<em>" + inline_html(s.substr(i + 1, end - i - 1), base) + "</em>";
      i = end + 1;
    } else {
      out += escape(s.substr(i++, 1));
    }
  }
  return out;
}

// Anchor id from heading text: lowercase ASCII letters and digits (UTF-8 kept), runs of anything else as '-'.
std::string slug(std::string_view text) {
  std::string id;
  for (char c : text)
    if (is_alnum(c) || static_cast<unsigned char>(c) >= 0x80)
      id += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    else if (!id.empty() && id.back() != '-') id += '-';
  while (!id.empty() && id.back() == '-') id.pop_back();
  return id.empty() ? "section" : id;
}

int heading_level(std::string_view t) {
  const auto n = t.find_first_not_of('#');
  const auto level = n == npos ? t.size() : n;
  return level >= 1 && level <= 6 && (n == npos || t[n] == ' ') ? static_cast<int>(level) : 0;
}

struct Item { bool ordered; int number; std::string_view text; };

std::optional<Item> list_item(std::string_view line) {
  const auto t = trim(line);
  if (t.starts_with("- ") || t.starts_with("* ")) return Item{false, 1, trim(t.substr(2))};
  const auto d = std::min(t.find_first_not_of("0123456789"), t.size());
  int number = 1;
  if (d == 0 || d > 9 || !t.substr(d).starts_with(". ")) return std::nullopt;
  std::from_chars(t.data(), t.data() + d, number);
  return Item{true, number, trim(t.substr(d + 2))};
}

// Cells of a pipe-table row; "\|" is a literal pipe, as in GitHub Markdown.
std::vector<std::string> split_row(std::string_view t) {
  if (t.starts_with('|')) t.remove_prefix(1);
  if (t.ends_with('|') && !t.ends_with("\\|")) t.remove_suffix(1);
  std::vector<std::string> cells(1);
  for (std::size_t i = 0; i < t.size(); ++i)
    if (t[i] == '\\' && i + 1 < t.size() && t[i + 1] == '|') cells.back() += t[++i];
    else if (t[i] == '|') cells.emplace_back();
    else cells.back() += t[i];
  for (auto& c : cells) c = std::string(trim(c));
  return cells;
}

bool is_separator(std::string_view line) {
  const auto t = trim(line);
  if (t.find('|') == npos) return false;
  for (const auto& c : split_row(t))
    if (c.empty() || c.find_first_not_of(":-") != npos || c.find('-') == npos) return false;
  return true;
}

bool looks_numeric(std::string_view s) {
  if (s.ends_with('%')) s.remove_suffix(1);
  if (s.starts_with('+')) s.remove_prefix(1);
  double v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return !s.empty() && ec == std::errc() && end == s.data() + s.size();
}

bool is_block_image(std::string_view t) {
  std::string_view alt, src;
  return t.starts_with("![") && parse_link(t, 1, alt, src) == t.size();
}

bool starts_block(const std::vector<std::string>& lines, std::size_t k) {
  const auto t = trim(lines[k]);
  return t.starts_with("```") || heading_level(t) > 0 || list_item(t) || is_block_image(t) ||
         (t.find('|') != npos && k + 1 < lines.size() && is_separator(lines[k + 1]));
}

constexpr const char* css =
    "body{font-family:system-ui,-apple-system,'Segoe UI',Helvetica,Arial,sans-serif;max-width:1100px;"
    "margin:2em auto;padding:0 1em;line-height:1.5;color:#222}\n"
    ".table{overflow-x:auto} table{border-collapse:collapse;margin:1em 0}\n"
    "th,td{border:1px solid #bbb;padding:.25em .6em;font-variant-numeric:tabular-nums}\n"
    "th{background:#e8e8e8;text-align:left} tbody tr:nth-child(even){background:#f5f5f5}\n"
    "img{max-width:100%;height:auto} figure{margin:1em 0} figcaption{color:#555;font-size:.9em}\n"
    "code{font-family:ui-monospace,Menlo,Consolas,monospace;font-size:.9em;background:#f2f2f2;padding:0 .2em}\n"
    "pre{background:#f2f2f2;padding:.8em;overflow-x:auto} pre code{padding:0}\n"
    ".missing{color:#b00000;font-weight:bold}\n";

// The table whose header is lines[k] (its separator lines[k + 1]); returns the line after it.
std::size_t table_html(const std::vector<std::string>& lines, std::size_t k, const fs::path& base, std::string& body) {
  const auto header = split_row(trim(lines[k]));
  std::vector<std::string> align;
  for (const auto& c : split_row(trim(lines[k + 1])))
    align.push_back(c.back() == ':' ? (c.front() == ':' ? "center" : "right") : (c.front() == ':' ? "left" : ""));
  const auto cell = [&](const char* tag, const std::string& text, std::size_t c) {
    // An explicit ':' alignment wins; otherwise numbers line up on the right.
    auto a = c < align.size() ? align[c] : "";
    if (a.empty() && tag[1] == 'd' && looks_numeric(text)) a = "right";
    std::string out = "<";  // appended piecewise: GCC 12 -O3 warns falsely (-Wrestrict) on the + chain
    out += tag;
    if (!a.empty()) out += " style=\"text-align:" + a + "\"";
    out += ">";
    out += inline_html(text, base);
    out += "</";
    out += tag;
    out += ">";
    return out;
  };
  body += "<div class=\"table\"><table>\n<thead><tr>";
  for (std::size_t c = 0; c < header.size(); ++c) body += cell("th", header[c], c);
  body += "</tr></thead>\n<tbody>\n";
  for (k += 2; k < lines.size() && trim(lines[k]).find('|') != npos; ++k) {
    const auto row = split_row(trim(lines[k]));
    body += "<tr>";
    for (std::size_t c = 0; c < header.size(); ++c) body += cell("td", c < row.size() ? row[c] : "", c);
    body += "</tr>\n";
  }
  body += "</tbody></table></div>\n";
  return k;
}

// The list whose first item is `first` (lines[k]); returns the line after it.
template <class Item>
std::size_t list_html(const std::vector<std::string>& lines, std::size_t k, const Item& first, const fs::path& base, std::string& body) {
  std::vector<std::string> items;
  while (k < lines.size()) {
    if (const auto it = list_item(lines[k])) {
      if (it->ordered != first.ordered) break;
      items.emplace_back(it->text);
    } else if (trim(lines[k]).empty() || starts_block(lines, k)) {
      break;
    } else {
      items.back() += "\n" + std::string(trim(lines[k]));  // a wrapped item continues
    }
    ++k;
  }
  const std::string tag = first.ordered ? "ol" : "ul";
  const bool start = first.ordered && first.number != 1;
  body += "<" + tag + (start ? " start=\"" + std::to_string(first.number) + "\"" : "") + ">\n";
  for (const auto& item : items) body += "<li>" + inline_html(item, base) + "</li>\n";
  body += "</" + tag + ">\n";
  return k;
}
}  // namespace

std::string markdown_to_html(const std::string& markdown, const fs::path& base, const std::string& title) {
  std::vector<std::string> lines;
  std::istringstream in(markdown);
  for (std::string line; std::getline(in, line);)
    lines.push_back(line.ends_with('\r') ? line.substr(0, line.size() - 1) : line);
  std::string body;
  std::map<std::string, int> ids;  // repeated headings ("Results") still need distinct anchors
  for (std::size_t k = 0; k < lines.size();) {
    const auto t = trim(lines[k]);
    if (t.empty()) {
      ++k;
    } else if (t.starts_with("```")) {
      body += "<pre><code>";
      for (++k; k < lines.size() && !trim(lines[k]).starts_with("```"); ++k) body += escape(lines[k]) + "\n";
      body += "</code></pre>\n";
      ++k;
    } else if (const int level = heading_level(t)) {
      const auto text = trim(t.substr(static_cast<std::size_t>(level)));
      auto id = slug(text);
      if (const int seen = ++ids[id]; seen > 1) id += "-" + std::to_string(seen);
      const auto h = std::to_string(level);
      body += "<h" + h + " id=\"" + id + "\">" + inline_html(text, base) + "</h" + h + ">\n";
      ++k;
    } else if (is_block_image(t)) {
      std::string_view alt, src;
      parse_link(t, 1, alt, src);
      body += image(alt, src, base, true);
      ++k;
    } else if (t.find('|') != npos && k + 1 < lines.size() && is_separator(lines[k + 1])) {
      k = table_html(lines, k, base, body);
    } else if (const auto first = list_item(t)) {
      k = list_html(lines, k, *first, base, body);
    } else {
      std::string text(t);
      for (++k; k < lines.size() && !trim(lines[k]).empty() && !starts_block(lines, k); ++k)
        text += "\n" + std::string(trim(lines[k]));
      body += "<p>" + inline_html(text, base) + "</p>\n";
    }
  }
  return "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
         "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>" +
         escape(title) + "</title>\n<style>\n" + css + "</style>\n</head>\n<body>\n" + body + "</body>\n</html>\n";
}

}  // namespace vrquad::studies
