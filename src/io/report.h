// The HTML reports of simulate, identify, optimize and analyze: one self-contained file a person
// opens offline. Inline SVG (gnuplot's files, read back and inlined) and one CSS block; no
// script, no font or stylesheet to fetch, no resource outside the file. Every string that comes
// from a user's file (run names, descriptions, paths) is escaped. A report is built from the
// JSON, CSV and SVG files its command has just written, read back, so that no number exists only
// in the HTML.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "io/json_reader.h"

namespace hydtune::report {

// Text as HTML text or attribute value: & < > " ' escaped.
std::string Escape(const std::string& text);

// A number for a table: %.4g (or `fmt`); "-" for NaN or a JSON null, "inf" for infinity.
std::string Num(double v, const char* fmt = "%.4g");
// A JSON value for a table: a number as Num, a string escaped, a bool as yes/no, null as "-",
// anything else as compact escaped JSON.
std::string Value(const Json& v, const char* fmt = "%.4g");

// A table: the header and the cells are HTML already (escape text with Escape, or use Value).
// A cell starting with a digit, a sign or "-"/"inf" is right-aligned as a number; Styled gives
// a cell a class of the CSS block instead ("ok", "bad", "n").
std::string Styled(const std::string& css_class, const std::string& html);
struct Table {
  std::string caption;  // HTML
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::string Html() const;
};

// A gnuplot SVG's text inlined into HTML: the XML prolog, DOCTYPE, comments and <title> before
// the drawing dropped, the namespace declarations removed (HTML's parser needs none), explicit
// width and height from the viewBox, and every id (and every reference "#id") prefixed with
// `id_prefix` so that several plots in one page do not share ids. Any <script> or external
// reference is removed. "" if `svg` is not an SVG.
std::string InlineSvg(const std::string& svg, const std::string& id_prefix);

// A correlation matrix as an SVG heat map drawn by code: one cell per entry, blue (-1) through
// white (0) to red (+1), the value printed in it, the parameter names along both axes.
std::string HeatMap(const std::vector<std::string>& labels,
                    const std::vector<std::vector<double>>& matrix);

// A CSV file read back: its header and its numbers (an empty or non-numeric field is NaN; a
// column of text keeps its text in `text`). InputError if it cannot be read.
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  std::vector<std::vector<std::string>> text;  // the fields as written, row by row
  int Column(const std::string& name) const;    // -1 if absent
  std::vector<double> Values(const std::string& name) const;  // empty if absent
};
Csv ReadCsv(const std::string& path);

// A page: a title, sections in order, one CSS block, no script.
class Page {
 public:
  explicit Page(const std::string& title);
  void Heading(const std::string& text, int level = 2);  // text is escaped
  void Paragraph(const std::string& html);               // HTML
  void Note(const std::string& html);                    // a highlighted remark (HTML)
  void Add(const Table& t);
  void AddHtml(const std::string& html);
  // The SVG at `svg_path` inlined under a caption, when the command wrote it in this run
  // (`written`); otherwise, or when it cannot be read, a note where the plot would be that says
  // why (`missing_reason`, e.g. "--no-plots", or gnuplot's warning).
  void Plot(const std::string& svg_path, bool written, const std::string& caption,
            const std::string& missing_reason);
  // The data files the report was built from, as a list at the end.
  void Sources(const std::vector<std::string>& files);
  std::string Html() const;

 private:
  std::string title_, body_;
  int plots_ = 0;
};

// Writes the report atomically (WriteFileAtomic); InputError, before writing, if `path` is one
// of `inputs` (RefuseOverwrite).
void WriteReport(const std::string& path, const std::string& html,
                 const std::vector<std::string>& inputs);

// The file name of a path (after the last '/').
std::string BaseName(const std::string& path);

}  // namespace hydtune::report
