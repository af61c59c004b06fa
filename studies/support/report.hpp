#pragma once
// Turns the Markdown report a study writes into one HTML page with its figures embedded, so the
// report can be mailed or archived as a single file. Only the Markdown the studies emit is understood
// (headings, paragraphs, pipe tables, one-level lists, fenced code, `code`, **bold**, *italic*, links
// and images); anything else is shown as escaped text rather than guessed at.
#include <filesystem>
#include <string>
#include <string_view>

namespace vrquad::studies {

// Base64 (RFC 4648, with padding) of arbitrary bytes.
std::string base64(std::string_view bytes);

// One standalone HTML page (UTF-8, inline CSS, no external resources) from `markdown`.
// Image references ![alt](relative/path.png) are read relative to `base` and embedded as data URIs
// (PNG, or JPEG/SVG/GIF by extension); an image that cannot be read is shown as a visible
// "[missing image: path]" note instead of throwing, so one lost figure does not lose the report.
std::string markdown_to_html(const std::string& markdown, const std::filesystem::path& base,
                             const std::string& title);

}  // namespace vrquad::studies
