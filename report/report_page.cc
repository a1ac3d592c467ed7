// The page of `shct report`: the data inlined with the assets, written atomically; see
// report/report.h.
#include <chrono>

#include "core/version.h"
#include "io/atomic_file.h"
#include "report/assets.h"
#include "report/report.h"

namespace shct {

using Json = nlohmann::ordered_json;

std::string JsonForScript(const Json& data) {
  const std::string text = data.dump(-1, ' ', false, Json::error_handler_t::replace);
  std::string out;
  out.reserve(text.size() + text.size() / 64);
  for (char c : text) {
    switch (c) {
      case '<':
        out += "\\u003c";
        break;
      case '>':
        out += "\\u003e";
        break;
      case '&':
        out += "\\u0026";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string EscapeHtml(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string RenderReportHtml(const Json& data, const std::string& title) {
  std::string html;
  html +=
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; "
      "script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src data:\">\n"
      "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
      "<meta name=\"generator\" content=\"shct " SHCT_VERSION "\">\n<title>";
  html += EscapeHtml(title);
  html += "</title>\n<style>\n";
  html += report_assets::UplotCss();
  html += "\n</style>\n<style>\n";
  html += report_assets::ReportCss();
  html += "\n</style>\n</head>\n<body>\n<main id=\"report\">\n<h1 id=\"title\">";
  html += EscapeHtml(title);
  html +=
      "</h1>\n<noscript><p>This report draws its tables and plots with JavaScript; "
      "enable it to see them.</p></noscript>\n</main>\n"
      "<script type=\"application/json\" id=\"report-data\">";
  html += JsonForScript(data);
  html += "</script>\n<script>\n";
  html += report_assets::UplotJs();
  html += "\n</script>\n<script>\n";
  html += report_assets::ReportJs();
  html += "\n</script>\n</body>\n</html>\n";
  return html;
}

Status WriteReport(const ReportInputs& inputs,
                   const ReportOptions& options,
                   const std::string& out_path,
                   ReportStats* stats,
                   Warnings* warnings) {
  const auto start = std::chrono::steady_clock::now();
  StatusOr<Json> data = BuildReportData(inputs, options, warnings);
  if (!data.ok()) return data.status();
  const std::string html = RenderReportHtml(*data, (*data)["title"].get<std::string>());
  SHCT_RETURN_IF_ERROR(WriteFileAtomically(out_path, html));
  if (stats) {
    stats->html_bytes = html.size();
    stats->points = (*data)["points"].get<size_t>();
    stats->trials = (*data)["trials"].size();
    const size_t q =
        (*data)["verification"].is_null()
            ? 0
            : (*data)["verification"]["quantities"].size() +
                  (*data)["verification"]["errors"].size() +
                  // The consistency χ²/dof, when the file has the column.
                  ((*data)["verification"]["consistency"]["chi2"].is_null() ? 0 : 1);
    // Per trial: residuals and histogram; channels: S, angle, offset per group
    // present, and the three position views of the accelerometers.
    const Json* mp = data->contains("multipos") ? &(*data)["multipos"] : nullptr;
    stats->plots = 2 * stats->trials + q +
                   ((*data)["channels"]["accelerometers"].empty() ? 0 : 3) +
                   // The positions (not estimated by the multi-position method).
                   ((*data)["channels"]["accelerometers"].empty() || mp ? 0 : 3) +
                   ((*data)["channels"]["gyroscopes"].empty() ? 0 : 3) +
                   (mp ? (*mp)["plots"].get<size_t>() : 0);
    if (mp) stats->trials = 1;
    stats->seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return Status::Ok();
}

}  // namespace shct
