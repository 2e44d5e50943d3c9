#include "refine/qc/batch_index.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include "refine/core/atomic_file.h"
#include "refine/core/errors.h"
#include "refine/qc/html.h"
#include "refine/qc/qc_summary.h"

namespace fs = std::filesystem;

namespace refine {
namespace {

// Click a column's header to sort by it (numbers by value), again to reverse.
constexpr const char* kSortScript = R"(<script>
document.querySelectorAll('#runs th').forEach((th, col) => th.addEventListener('click', () => {
  const body = document.querySelector('#runs tbody');
  const rows = Array.from(body.rows);
  const up = th.dataset.order !== 'up';
  th.dataset.order = up ? 'up' : 'down';
  const key = r => r.cells[col].dataset.sort ?? r.cells[col].textContent;
  rows.sort((a, b) => {
    const x = key(a), y = key(b), nx = parseFloat(x), ny = parseFloat(y);
    const c = !isNaN(nx) && !isNaN(ny) ? nx - ny : x.localeCompare(y);
    return up ? c : -c;
  });
  rows.forEach(r => body.appendChild(r));
}));
</script>
)";

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string cell(const std::string& text, const std::string& sort_key, bool is_text = false) {
  return std::string("<td") + (is_text ? " class=\"text\"" : "") + " data-sort=\"" +
         html_escape(sort_key) + "\">" + text + "</td>";
}

}  // namespace

int write_batch_index(const std::string& output, const std::vector<std::string>& run_dirs) {
  const fs::path base = fs::absolute(output).parent_path();
  std::ostringstream rows;
  int failed = 0;
  for (const std::string& dir : run_dirs) {
    const fs::path page = fs::absolute(dir) / "index.html";
    // The run is named by its directory (qc/sub-01), the mesh it refined shown below that.
    fs::path named = fs::absolute(dir).lexically_normal();
    if (named.filename().empty()) named = named.parent_path();  // "dir/"
    const std::string run = named.filename().string();
    const std::string link = html_escape(fs::relative(page, base).generic_string());
    QcSummary s;
    bool has_summary = true;
    try {
      s = read_qc_summary((fs::path(dir) / "summary.json").string());
    } catch (const InvalidInput& e) {
      has_summary = false;
      s.name = "-";
      s.exit_code = -1;
      s.exit_status = e.what();
    }
    const bool bad = !has_summary || s.exit_code != 0;
    failed += bad;
    rows << "<tr class=\"" << (bad ? "failed" : "ok") << "\" data-exit-code=\"" << s.exit_code
         << "\">";
    const std::string thumb = slurp(fs::path(dir) / "thumbnail.png");
    rows << cell(thumb.empty()
                     ? "-"
                     : "<a href=\"" + link + "\">" +
                           png_img(thumb, 0, 0, run + " thumbnail", false, "class=\"thumbnail\"") +
                           "</a>",
                 run, true);
    rows << cell("<a href=\"" + link + "\">" + html_escape(run) + "</a><br><small>" +
                     html_escape(s.name) + "</small>",
                 run, true);
    if (has_summary) {
      rows << cell(format_number(s.mean_q_area), std::to_string(s.mean_q_area))
           << cell(format_number(s.min_angle_deg), std::to_string(s.min_angle_deg))
           << cell(format_number(s.edge_fit_mean_mm), std::to_string(s.edge_fit_mean_mm))
           << cell(format_number(s.edge_fit_p95_mm), std::to_string(s.edge_fit_p95_mm))
           << cell(std::to_string(s.vertices), std::to_string(s.vertices));
    } else {
      for (int i = 0; i < 5; ++i) rows << cell("-", "");
    }
    rows << cell(std::string(bad ? "<b>FAILED</b> " : "") +
                     (has_summary ? std::to_string(s.exit_code) + ": " : "") +
                     html_escape(s.exit_status),
                 std::to_string(s.exit_code), true);
    std::string warnings;
    for (const auto& w : s.warnings) warnings += "<li>" + html_escape(w) + "</li>";
    rows << cell(std::to_string(s.warnings.size()) +
                     (warnings.empty() ? "" : "<ul>" + warnings + "</ul>"),
                 std::to_string(s.warnings.size()), true)
         << "</tr>\n";
  }
  std::ostringstream body;
  body << "<h1>refine-mesh QC: " << run_dirs.size() << " runs, " << failed
       << " failed</h1>\n<p>Click a column's header to sort by it. Failed runs (exit code other "
          "than 0, or no QC summary) are marked.</p>\n<table id=\"runs\">\n<thead><tr>"
          "<th class=\"text\">surface</th><th class=\"text\">run</th><th>mean q_area</th>"
          "<th>smallest angle</th><th>edge fit mean mm</th><th>edge fit p95 mm</th>"
          "<th>vertices</th><th class=\"text\">exit</th><th class=\"text\">warnings</th>"
          "</tr></thead>\n<tbody>\n"
       << rows.str() << "</tbody>\n</table>\n"
       << kSortScript;
  write_file_atomically(output, [&](std::ostream& o) {
    o << html_page("refine-mesh QC batch", "th { cursor: pointer; }\n", body.str());
  });
  return failed;
}

}  // namespace refine
