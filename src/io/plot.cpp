#include "io/plot.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <iterator>
#include <sstream>

#include "io/replace_file.h"

extern char** environ;

namespace hydtune {

int RunProgram(const std::vector<std::string>& argv, const std::string& stderr_file) {
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, STDERR_FILENO,
                                   stderr_file.empty() ? "/dev/null" : stderr_file.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid;
  const int rc = posix_spawnp(&pid, args[0], &fa, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) return -1;
  int status = 0;
  if (waitpid(pid, &status, 0) < 0) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string GnuplotQuote(const std::string& s) {
  std::string o = "'";
  for (char c : s) {
    if (c == '\'') o += "''";
    else o += c;
  }
  return o + "'";
}

std::string SummarizeGnuplotError(const std::string& err) {
  // gnuplot's message is its last line that is neither blank nor the echoed script line nor
  // the caret under it: "\"x.gp\" line 12: all points y value undefined!".
  std::istringstream in(err);
  std::string line, last;
  while (std::getline(in, line)) {
    const auto b = line.find_first_not_of(" \t^");
    if (b == std::string::npos) continue;
    if (line.find("line ") != std::string::npos && line.find(':') != std::string::npos)
      last = line.substr(line.find(':', line.find("line ")) + 1);
    else if (last.empty() || line.rfind("warning", b) == b)
      last = line.substr(b);
  }
  const auto b = last.find_first_not_of(" ");
  last = b == std::string::npos ? "" : last.substr(b);
  while (!last.empty() && (last.back() == '!' || last.back() == ' ')) last.pop_back();
  if (last.find("undefined") != std::string::npos || last.find("no valid points") != std::string::npos)
    return "no finite points to draw (" + last + ")";
  if (last.size() > 160) last = last.substr(0, 157) + "...";
  return last.empty() ? "no message" : last;
}

std::optional<std::string> RunGnuplot(const std::string& script_text, const std::string& tmp_svg,
                                      const std::string& svg) {
  const std::string script = svg + ".tmp." + std::to_string(getpid()) + ".gp";
  const std::string err_file = script + ".err";
  {
    std::ofstream f(script);
    f << script_text;
    if (!f) return "plot skipped: cannot write " + script;
  }
  const int rc = RunProgram({"gnuplot", script}, err_file);
  std::remove(script.c_str());
  std::string err;
  {
    std::ifstream f(err_file);
    err.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  }
  std::remove(err_file.c_str());
  if (rc != 0) {
    std::remove(tmp_svg.c_str());
    return rc < 0 ? "plot skipped: gnuplot is not installed (apt-get install gnuplot-nox)"
                  : "plot skipped: gnuplot failed on " + svg + ": " + SummarizeGnuplotError(err);
  }
  if (ReplaceFile(tmp_svg, svg) != 0) {
    std::remove(tmp_svg.c_str());
    return "plot skipped: cannot rename to " + svg;
  }
  return std::nullopt;
}



std::optional<std::string> PlotPareto(const std::string& csv, const std::string& svg,
                                      const std::string& title,
                                      const std::vector<double>& floors_s,
                                      const std::vector<double>& infeasible_s) {
  const std::string tmp_svg = svg + ".tmp." + std::to_string(getpid()) + ".svg";
  std::ostringstream g;
  g.precision(12);
  g << "set terminal svg size 800,500 dynamic noenhanced font 'sans,11'\n"
    << "set output " << GnuplotQuote(tmp_svg) << "\n"
    << "set datafile separator ','\n"
    << "set title " << GnuplotQuote(title) << "\n"
    << "set grid\nset key below\nset logscale x\nset offsets 0, 0, graph 0.05, graph 0.05\n";
  if (!floors_s.empty()) {
    g << "set xrange [" << 1e3 * floors_s.front() / 1.4 << ":" << 1e3 * floors_s.back() * 1.4
      << "]\nset xtics (";
    for (std::size_t i = 0; i < floors_s.size(); ++i)
      g << (i ? ", " : "") << 1e3 * floors_s[i];
    g << ")\n";
  }
  // Nothing to draw: fixed ranges, so that gnuplot still draws the axes and the marks.
  if (!floors_s.empty() && infeasible_s.size() >= floors_s.size())
    g << "set yrange [0:1]\nset y2range [0:1]\n";
  for (double f : infeasible_s)
    g << "set arrow from " << 1e3 * f << ", graph 0 to " << 1e3 * f
      << ", graph 1 nohead dt 3 lw 1.5 lc rgb 'red'\nset label 'no feasible gains' at " << 1e3 * f
      << ", graph 0.5 center rotate by 90 offset -1,0 tc rgb 'red'\n";
  g << "set xlabel 'delay-margin floor min_delay_margin [ms]'\n"
    << "set ylabel 'best feasible cost'\n"
    << "set y2label 'achieved delay margin [ms]'\nset y2tics\nset ytics nomirror\n"
    << "plot " << GnuplotQuote(csv) << " every ::1 using ($1*1e3):($2 > 0.5 ? $3 : 1/0) "
    << "with linespoints lw 2 pt 7 title 'best feasible cost', '' every ::1 using "
    << "($1*1e3):($2 > 0.5 ? $4*1e3 : 1/0) axes x1y2 with linespoints dt 2 pt 6 "
    << "title 'achieved delay margin (right axis)'\n"
    << "set output\n";
  return RunGnuplot(g.str(), tmp_svg, svg);
}

std::optional<std::string> PlotRun(const RunTrace& tr, const PlantParams<double>& plant,
                                   const std::string& csv, const std::string& svg,
                                   const std::string& title, std::pair<double, double> window) {
  auto col = [&](const char* n) { return std::to_string(tr.Column(n) + 1); };
  const std::string L = std::to_string(plant.retracted_length);
  const std::string tmp_svg = svg + ".tmp." + std::to_string(getpid()) + ".svg";
  // A four-way plant's two chamber pressures in place of p_c.
  const bool four_way = plant.configuration == Configuration::kFourWay;
  const std::string pressures =
      four_way ? col("pa") + "*1e-6) with lines title 'p_a', '' every ::1 using 1:($" + col("pb") +
                     "*1e-6) with lines title 'p_b'"
               : col("pc") + "*1e-6) with lines title 'p_c'";
  std::ostringstream g;
  g.precision(10);
  const double w0 = window.first, w1 = window.second;
  g << "set terminal svg size 900,900 dynamic noenhanced font 'sans,11'\n"
    << "set output " << GnuplotQuote(tmp_svg) << "\n"
    << "set datafile separator ','\n"
    << "set multiplot layout 3,1 title " << GnuplotQuote(title) << "\n"
    << "set grid\nset key below horizontal\n"
    << "set ylabel 'extension x - L [mm]'\n"
    << "set arrow 1 from " << w0 << ", graph 0 to " << w0 << ", graph 1 nohead dt 2 lw 1.5 lc rgb 'red'\n"
    << "set arrow 2 from " << w1 << ", graph 0 to " << w1 << ", graph 1 nohead dt 2 lw 1.5 lc rgb 'red'\n"
    << "plot " << GnuplotQuote(csv) << " every ::1 using 1:(($" << col("ref") << "-" << L
    << ")*1e3) with lines lw 2 title 'reference', '' every ::1 using 1:(($" << col("x") << "-"
    << L << ")*1e3) with lines lc rgb '#009e73' title 'x', NaN with lines dt 2 lw 1.5 lc rgb 'red' "
    << "title 'metrics window " << w0 << " - " << w1 << " s (red dashed)'\n"
    << "unset arrow\n"
    << "set ylabel 'error x - x_ref [mm]'\nset xrange [" << w0 << ":" << w1 << "]\n"
    << "plot " << GnuplotQuote(csv) << " every ::1 using 1:(($" << col("x") << "-$" << col("ref")
    << ")*1e3) with lines title 'error over the metrics window " << w0 << " - " << w1 << " s'\n"
    << "unset xrange\nset autoscale x\n"
    << "set ylabel '" << (four_way ? "p_a, p_b" : "p_c")
    << " [MPa]'\nset y2label 'spool [mm]'\nset y2tics\nset ytics nomirror\n"
    << "set xlabel 't [s]'\n"
    << "plot " << GnuplotQuote(csv) << " every ::1 using 1:($" << pressures
    << ", '' every ::1 using 1:($" << col("xv")
    << "*1e3) axes x1y2 with lines title 'x_v', '' every ::1 using 1:($" << col("u")
    << "*1e3) axes x1y2 with lines dt 2 title 'u (saturated)'\n"
    << "unset multiplot\nset output\n";
  return RunGnuplot(g.str(), tmp_svg, svg);
}

std::optional<std::string> PlotPanels(const std::string& svg, const std::string& title,
                                      const std::vector<PlotPanel>& panels, int width,
                                      int height) {
  const std::string tmp_svg = svg + ".tmp." + std::to_string(getpid()) + ".svg";
  if (height <= 0) height = 120 + 330 * static_cast<int>(panels.size());
  std::ostringstream g;
  g.precision(10);
  g << "set terminal svg size " << width << "," << height << " dynamic noenhanced font 'sans,11'\n"
    << "set output " << GnuplotQuote(tmp_svg) << "\n";
  int block = 0;
  for (const PlotPanel& p : panels)
    for (const PlotLine& l : p.lines) {
      g << "$d" << block++ << " << EOD\n";
      for (std::size_t i = 0; i < l.x.size() && i < l.y.size(); ++i)
        g << l.x[i] << " " << l.y[i] << "\n";
      g << "EOD\n";
    }
  g << "set multiplot layout " << panels.size() << ",1 title " << GnuplotQuote(title) << "\n"
    << "set grid\nset key outside right top\n";
  block = 0;
  for (const PlotPanel& p : panels) {
    g << "set xlabel " << GnuplotQuote(p.xlabel) << "\nset ylabel " << GnuplotQuote(p.ylabel) << "\n"
      << (p.logx ? "set logscale x\n" : "unset logscale x\n");
    for (const std::string& e : p.extra) g << e << "\n";
    std::string plot;
    for (const PlotLine& l : p.lines) {
      const bool empty = l.x.empty() || l.y.empty();
      const int id = block++;
      if (empty) continue;
      plot += (plot.empty() ? "plot " : ", ") + std::string("$d") + std::to_string(id) +
              " using 1:2 with " + l.style + " title " + GnuplotQuote(l.title);
    }
    // An empty panel still takes its place in the layout.
    g << (plot.empty() ? "plot NaN notitle" : plot) << "\n"
      << "unset arrow\nunset label\nunset object\nset size noratio\nunset xrange\n"
         "unset logscale y\nset ytics auto\nset autoscale\n";
  }
  g << "unset multiplot\nset output\n";
  return RunGnuplot(g.str(), tmp_svg, svg);
}

}  // namespace hydtune
