#include "io/report.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

#include "core/errors.h"
#include "io/experiment.h"

namespace hydtune::report {
namespace {

// One CSS block for every report: system fonts only (nothing to fetch), wide tables scroll.
constexpr const char* kCss = R"(
:root { color-scheme: light; }
body { font-family: system-ui, -apple-system, "Segoe UI", "DejaVu Sans", sans-serif;
       font-size: 15px; line-height: 1.45; color: #1d1d1f; background: #fff;
       max-width: 1180px; margin: 0 auto; padding: 20px 28px 60px; }
h1 { font-size: 1.6em; margin: 0.2em 0 0.3em; }
h2 { font-size: 1.25em; margin: 1.8em 0 0.5em; padding-bottom: 0.2em;
     border-bottom: 2px solid #d8dee6; }
h3 { font-size: 1.05em; margin: 1.3em 0 0.4em; }
p { margin: 0.4em 0 0.8em; }
code { font-family: "DejaVu Sans Mono", monospace; font-size: 0.92em; background: #f2f4f7;
       padding: 0 3px; border-radius: 3px; }
.wrap { overflow-x: auto; margin: 0.4em 0 1em; }
table { border-collapse: collapse; font-size: 0.9em; }
caption { caption-side: top; text-align: left; font-weight: 600; padding: 0 0 4px; }
th, td { border: 1px solid #d0d6de; padding: 3px 8px; vertical-align: top; }
th { background: #eef1f5; text-align: left; font-weight: 600; }
td.n { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
tr:nth-child(even) td { background: #fafbfc; }
td.ok { color: #176f2c; font-weight: 600; }
td.bad { color: #b3261e; font-weight: 600; }
tr.hi td { background: #fff6d5; }
.note { background: #fff7d6; border-left: 4px solid #d9a400; padding: 6px 12px;
        margin: 0.6em 0 1em; }
.missing { background: #f4f5f7; border: 1px dashed #9aa3ad; color: #3d4650; padding: 18px;
           margin: 0.6em 0 1.2em; text-align: center; }
figure { margin: 0.6em 0 1.6em; }
figcaption { font-size: 0.9em; color: #3d4650; margin: 0 0 4px; }
svg.plot, svg.heat { display: block; max-width: 100%; height: auto; background: #fff; }
ul.sources { font-size: 0.88em; color: #3d4650; }
footer { margin-top: 3em; font-size: 0.8em; color: #6b7480; }
)";

bool StartsWith(const std::string& s, std::size_t pos, const char* prefix) {
  const std::size_t n = std::char_traits<char>::length(prefix);
  if (pos + n > s.size()) return false;
  for (std::size_t i = 0; i < n; ++i)
    if (std::tolower(static_cast<unsigned char>(s[pos + i])) != prefix[i]) return false;
  return true;
}

// Removes every <tag ...>...</tag> (case-insensitive), and a lone <tag .../>.
std::string DropElements(const std::string& s, const char* tag) {
  const std::string open = std::string("<") + tag, close = std::string("</") + tag;
  std::string out;
  std::size_t i = 0;
  while (i < s.size()) {
    if (s[i] == '<' && StartsWith(s, i, open.c_str())) {
      const char next = i + open.size() < s.size() ? s[i + open.size()] : '>';
      if (next == '>' || next == ' ' || next == '/' || next == '\n' || next == '\t') {
        const std::size_t gt = s.find('>', i);
        if (gt == std::string::npos) break;
        if (s[gt - 1] == '/') {
          i = gt + 1;
          continue;
        }
        std::size_t j = gt + 1;
        while (j < s.size() && !(s[j] == '<' && StartsWith(s, j, close.c_str()))) ++j;
        const std::size_t end = s.find('>', j);
        i = end == std::string::npos ? s.size() : end + 1;
        continue;
      }
    }
    out += s[i++];
  }
  return out;
}

// Removes every <!-- ... --> comment.
std::string DropComments(const std::string& s) {
  std::string out;
  std::size_t i = 0;
  while (i < s.size()) {
    const std::size_t c = s.find("<!--", i);
    if (c == std::string::npos) {
      out.append(s, i, std::string::npos);
      break;
    }
    out.append(s, i, c - i);
    const std::size_t e = s.find("-->", c + 4);
    i = e == std::string::npos ? s.size() : e + 3;
  }
  return out;
}

bool NameChar(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.' ||
         c == ':';
}

// The start tag `<svg ...>` without its namespace declarations, with width, height, class
// and role.
std::string SvgStartTag(const std::string& tag) {
  std::string out;
  std::size_t i = 0;
  double w = 0, h = 0;
  while (i < tag.size()) {
    const bool at_attr = i > 0 && std::isspace(static_cast<unsigned char>(tag[i - 1]));
    if (at_attr && (StartsWith(tag, i, "xmlns") || StartsWith(tag, i, "width=") ||
                    StartsWith(tag, i, "height=") || StartsWith(tag, i, "class=") ||
                    StartsWith(tag, i, "role="))) {
      const std::size_t eq = tag.find('=', i);
      if (eq != std::string::npos && eq + 1 < tag.size() &&
          (tag[eq + 1] == '"' || tag[eq + 1] == '\'')) {
        const std::size_t end = tag.find(tag[eq + 1], eq + 2);
        if (end != std::string::npos) {
          i = end + 1;
          continue;
        }
      }
    }
    if (at_attr && StartsWith(tag, i, "viewbox=")) {
      double x0, y0;
      const char* v = tag.c_str() + i + 9;
      if (std::sscanf(v, "%lf %lf %lf %lf", &x0, &y0, &w, &h) != 4) w = h = 0;
    }
    out += tag[i++];
  }
  // Collapse the whitespace the removed attributes left.
  std::string tidy;
  for (char c : out) {
    const bool sp = std::isspace(static_cast<unsigned char>(c));
    if (sp && !tidy.empty() && std::isspace(static_cast<unsigned char>(tidy.back()))) continue;
    tidy += sp ? ' ' : c;
  }
  std::string extra = " class=\"plot\" role=\"img\"";
  if (w > 0 && h > 0) extra += " width=\"" + Num(w, "%g") + "\" height=\"" + Num(h, "%g") + "\"";
  const std::size_t close = tidy.rfind('>');
  tidy.insert(close == std::string::npos ? tidy.size() : close, extra);
  return tidy;
}

// href/src values that do not point inside the file are emptied.
std::string LocalReferencesOnly(const std::string& s) {
  std::string out;
  std::size_t i = 0;
  while (i < s.size()) {
    const bool at_attr = i > 0 && (std::isspace(static_cast<unsigned char>(s[i - 1])) ||
                                   s[i - 1] == ':');
    if (at_attr && (StartsWith(s, i, "href=") || StartsWith(s, i, "src="))) {
      const std::size_t eq = s.find('=', i);
      const char q = eq + 1 < s.size() ? s[eq + 1] : 0;
      const std::size_t end = (q == '"' || q == '\'') ? s.find(q, eq + 2) : std::string::npos;
      if (end != std::string::npos) {
        const std::string value = s.substr(eq + 2, end - eq - 2);
        out.append(s, i, eq + 2 - i);
        if (!value.empty() && value[0] == '#') out += value;
        out += q;
        i = end + 1;
        continue;
      }
    }
    if (StartsWith(s, i, "url(") && !StartsWith(s, i, "url(#")) {
      const std::size_t end = s.find(')', i);
      out += "none";
      i = end == std::string::npos ? s.size() : end + 1;
      continue;
    }
    out += s[i++];
  }
  return out;
}

// Prefixes every id and every "#id" reference (in quotes or url()).
std::string PrefixIds(const std::string& s, const std::string& prefix) {
  std::set<std::string> ids;
  for (std::size_t i = s.find("id="); i != std::string::npos; i = s.find("id=", i + 3)) {
    if (i == 0 || !std::isspace(static_cast<unsigned char>(s[i - 1]))) continue;
    const char q = i + 3 < s.size() ? s[i + 3] : 0;
    if (q != '"' && q != '\'') continue;
    const std::size_t end = s.find(q, i + 4);
    if (end != std::string::npos) ids.insert(s.substr(i + 4, end - i - 4));
  }
  if (ids.empty()) return s;
  std::string out;
  out.reserve(s.size() + s.size() / 20);
  for (std::size_t i = 0; i < s.size();) {
    // id="name"
    if (s.compare(i, 3, "id=") == 0 && i > 0 && std::isspace(static_cast<unsigned char>(s[i - 1])) &&
        i + 3 < s.size() && (s[i + 3] == '"' || s[i + 3] == '\'')) {
      const std::size_t end = s.find(s[i + 3], i + 4);
      if (end != std::string::npos && ids.count(s.substr(i + 4, end - i - 4))) {
        out.append(s, i, 4);
        out += prefix;
        i += 4;
        continue;
      }
    }
    // '#name' "#name" (#name)
    if (s[i] == '#' && i > 0 && (s[i - 1] == '"' || s[i - 1] == '\'' || s[i - 1] == '(')) {
      std::size_t j = i + 1;
      while (j < s.size() && NameChar(s[j])) ++j;
      if (j < s.size() && (s[j] == '"' || s[j] == '\'' || s[j] == ')') &&
          ids.count(s.substr(i + 1, j - i - 1))) {
        out += '#';
        out += prefix;
        ++i;
        continue;
      }
    }
    out += s[i++];
  }
  return out;
}

std::string Rgb(double v) {  // -1 blue, 0 white, +1 red
  v = std::clamp(std::isfinite(v) ? v : 0.0, -1.0, 1.0);
  const double a = std::fabs(v);
  const double r0 = v >= 0 ? 178 : 33, g0 = v >= 0 ? 24 : 102, b0 = v >= 0 ? 43 : 172;
  char buf[24];
  std::snprintf(buf, sizeof buf, "rgb(%d,%d,%d)", static_cast<int>(255 + (r0 - 255) * a),
                static_cast<int>(255 + (g0 - 255) * a), static_cast<int>(255 + (b0 - 255) * a));
  return buf;
}

bool NumericCell(const std::string& c) {
  if (c.empty()) return false;
  if (c == "-" || c == "inf" || c == "-inf") return true;
  std::size_t i = (c[0] == '-' || c[0] == '+') ? 1 : 0;
  return i < c.size() && (std::isdigit(static_cast<unsigned char>(c[i])) || c[i] == '.');
}

}  // namespace

std::string Escape(const std::string& text) {
  std::string o;
  o.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      case '\'': o += "&#39;"; break;
      default: o += c;
    }
  }
  return o;
}

std::string Num(double v, const char* fmt) {
  if (std::isnan(v)) return "-";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[48];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

std::string Value(const Json& v, const char* fmt) {
  if (v.is_null()) return "-";
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  if (v.is_number_integer()) return v.dump();
  if (v.is_number()) return Num(v.get<double>(), fmt);
  if (v.is_string()) return Escape(v.get<std::string>());
  return Escape(v.dump());
}

std::string Styled(const std::string& css_class, const std::string& html) {
  return "\x01" + css_class + "\x01" + html;
}

std::string Table::Html() const {
  std::ostringstream o;
  o << "<div class=\"wrap\"><table>";
  if (!caption.empty()) o << "<caption>" << caption << "</caption>";
  if (!header.empty()) {
    o << "<thead><tr>";
    for (const auto& h : header) o << "<th>" << h << "</th>";
    o << "</tr></thead>";
  }
  o << "<tbody>\n";
  for (const auto& r : rows) {
    o << "<tr>";
    for (const auto& c : r) {
      // A cell may carry its own class: "\x01class\x01text".
      if (c.size() > 1 && c[0] == '\x01') {
        const std::size_t e = c.find('\x01', 1);
        o << "<td class=\"" << c.substr(1, e - 1) << "\">" << c.substr(e + 1) << "</td>";
      } else {
        o << (NumericCell(c) ? "<td class=\"n\">" : "<td>") << c << "</td>";
      }
    }
    o << "</tr>\n";
  }
  o << "</tbody></table></div>\n";
  return o.str();
}

std::string InlineSvg(const std::string& svg, const std::string& id_prefix) {
  std::string s = DropComments(svg);
  std::size_t b = s.find("<svg");
  const std::size_t e = s.rfind("</svg>");
  if (b == std::string::npos || e == std::string::npos || e < b) return "";
  s = s.substr(b, e + 6 - b);
  const std::size_t gt = s.find('>');
  if (gt == std::string::npos) return "";
  s = SvgStartTag(s.substr(0, gt + 1)) + s.substr(gt + 1);
  for (const char* tag : {"script", "foreignobject", "title", "desc", "a"}) s = DropElements(s, tag);
  s = LocalReferencesOnly(s);
  return PrefixIds(s, id_prefix);
}

std::string HeatMap(const std::vector<std::string>& labels,
                    const std::vector<std::vector<double>>& matrix) {
  const int n = static_cast<int>(labels.size());
  std::size_t longest = 0;
  for (const auto& l : labels) longest = std::max(longest, l.size());
  // The column labels are slanted up to the right: room above and to the right for them.
  const int cell = 70, lw = 16 + static_cast<int>(7.2 * longest);
  const int top = 20 + static_cast<int>(4.3 * longest), legend = 60;
  const int w = lw + n * cell + static_cast<int>(6.0 * longest), h = top + n * cell + legend;
  std::ostringstream o;
  o << "<svg class=\"heat\" role=\"img\" viewBox=\"0 0 " << w << " " << h << "\" width=\"" << w
    << "\" height=\"" << h << "\" font-family=\"sans-serif\" font-size=\"12\">\n";
  for (int i = 0; i < n; ++i) {
    // Row labels on the left, column labels above (slanted).
    o << "<text x=\"" << lw - 8 << "\" y=\"" << top + i * cell + cell / 2 + 4
      << "\" text-anchor=\"end\">" << Escape(labels[i]) << "</text>\n";
    const int cx = lw + i * cell + cell / 2;
    o << "<text transform=\"translate(" << cx << "," << top - 8
      << ") rotate(-35)\" text-anchor=\"start\">" << Escape(labels[i]) << "</text>\n";
    for (int j = 0; j < n; ++j) {
      const double v = i < static_cast<int>(matrix.size()) &&
                               j < static_cast<int>(matrix[i].size())
                           ? matrix[i][j]
                           : NAN;
      o << "<rect x=\"" << lw + j * cell << "\" y=\"" << top + i * cell << "\" width=\"" << cell
        << "\" height=\"" << cell << "\" fill=\"" << Rgb(v)
        << "\" stroke=\"#ffffff\" stroke-width=\"2\"/>";
      o << "<text x=\"" << lw + j * cell + cell / 2 << "\" y=\"" << top + i * cell + cell / 2 + 4
        << "\" text-anchor=\"middle\" fill=\"" << (std::fabs(v) > 0.6 ? "#ffffff" : "#1d1d1f")
        << "\">" << Num(v, "%.3f") << "</text>\n";
    }
  }
  // The colour scale.
  const int ly = top + n * cell + 22, seg = 14;
  const int lx = lw;
  for (int k = 0; k <= 20; ++k)
    o << "<rect x=\"" << lx + k * seg << "\" y=\"" << ly << "\" width=\"" << seg
      << "\" height=\"12\" fill=\"" << Rgb(-1.0 + 0.1 * k) << "\"/>";
  o << "<rect x=\"" << lx << "\" y=\"" << ly << "\" width=\"" << 21 * seg
    << "\" height=\"12\" fill=\"none\" stroke=\"#9aa3ad\"/>\n";
  for (int k = 0; k <= 2; ++k)
    o << "<text x=\"" << lx + k * 10 * seg + seg / 2 << "\" y=\"" << ly + 28
      << "\" text-anchor=\"middle\">" << (k == 0 ? "-1" : k == 1 ? "0" : "+1") << "</text>";
  o << "\n</svg>\n";
  return o.str();
}

int Csv::Column(const std::string& name) const {
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return static_cast<int>(i);
  return -1;
}

std::vector<double> Csv::Values(const std::string& name) const {
  const int c = Column(name);
  std::vector<double> v;
  if (c < 0) return v;
  for (const auto& r : rows) v.push_back(c < static_cast<int>(r.size()) ? r[c] : NAN);
  return v;
}

Csv ReadCsv(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw InputError(path + ": cannot read the file back for the report");
  Csv c;
  std::string line;
  auto split = [](const std::string& l) {
    std::vector<std::string> out(1);
    for (char ch : l) {
      if (ch == ',') out.emplace_back();
      else if (ch != '\r') out.back() += ch;
    }
    return out;
  };
  if (!std::getline(f, line)) return c;
  c.header = split(line);
  while (std::getline(f, line)) {
    if (line.empty()) continue;
    std::vector<std::string> fields = split(line);
    std::vector<double> row;
    for (const auto& s : fields) {
      char* end = nullptr;
      const double v = std::strtod(s.c_str(), &end);
      row.push_back(!s.empty() && end && *end == '\0' ? v : NAN);
    }
    c.rows.push_back(std::move(row));
    c.text.push_back(std::move(fields));
  }
  return c;
}

Page::Page(const std::string& title) : title_(title) {}

void Page::Heading(const std::string& text, int level) {
  std::string h = "h";  // (not "h" + to_string: GCC 12 -Wrestrict false positive)
  h += std::to_string(std::clamp(level, 1, 4));
  body_ += "<" + h + ">" + Escape(text) + "</" + h + ">\n";
}
void Page::Paragraph(const std::string& html) { body_ += "<p>" + html + "</p>\n"; }
void Page::Note(const std::string& html) { body_ += "<div class=\"note\">" + html + "</div>\n"; }
void Page::Add(const Table& t) { body_ += t.Html(); }
void Page::AddHtml(const std::string& html) { body_ += html; }

void Page::Plot(const std::string& svg_path, bool written, const std::string& caption,
                const std::string& missing_reason) {
  std::string svg;
  if (written) {
    std::ifstream f(svg_path, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    std::string prefix = "p";
    prefix += std::to_string(++plots_);
    svg = InlineSvg(ss.str(), prefix + "-");
  }
  if (svg.empty()) {
    body_ += "<div class=\"missing\">Plot not drawn (" + Escape(BaseName(svg_path)) + "): " +
             Escape(written ? "the SVG could not be read back" : missing_reason) + "</div>\n";
    return;
  }
  body_ += "<figure><figcaption>" + caption + " &middot; <code>" + Escape(BaseName(svg_path)) +
           "</code></figcaption>\n" + svg + "</figure>\n";
}

void Page::Sources(const std::vector<std::string>& files) {
  body_ += "<h2>Data files</h2>\n<p>Every number and plot above is read back from these files, "
           "written by the same command:</p>\n<ul class=\"sources\">\n";
  for (const auto& f : files) body_ += "<li><code>" + Escape(f) + "</code></li>\n";
  body_ += "</ul>\n";
}

std::string Page::Html() const {
  return "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
         "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
         "<title>" + Escape(title_) + "</title>\n<style>" + kCss + "</style>\n</head>\n<body>\n"
         "<h1>" + Escape(title_) + "</h1>\n" + body_ +
         "<footer>Written by hydtune " HYDTUNE_VERSION
         ". A self-contained file: no script, nothing fetched.</footer>\n</body>\n</html>\n";
}

void WriteReport(const std::string& path, const std::string& html,
                 const std::vector<std::string>& inputs) {
  RefuseOverwrite({path}, inputs);
  WriteFileAtomic(path, html);
}

std::string BaseName(const std::string& path) {
  const std::size_t s = path.find_last_of('/');
  return s == std::string::npos ? path : path.substr(s + 1);
}

}  // namespace hydtune::report
