// The run report (DESIGN §1): report.json for machines, report.html for people.
// report.html is one self-contained file: PNG figures are embedded as data URIs,
// plots are inline SVG, no scripts or external resources, so it reads offline.
#pragma once

#include <deque>
#include <filesystem>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "core/config.h"

namespace compdisp {

struct PlotSeries {
    std::string name;
    std::vector<double> x, y;  // same length; non-finite points are skipped
};

struct Plot {
    std::string title;
    std::string x_label, y_label;
    std::vector<PlotSeries> series;
    bool log_x = false, log_y = false;  // log axes ignore values <= 0
};

// A standalone SVG line chart (axes with ticks, one coloured line per series, legend).
std::string render_svg(const Plot& plot, int width = 640, int height = 360);

// Axis ticks used by render_svg. nice_ticks: evenly spaced 1-2-5 step values with
// the first <= lo and the last >= hi (at most max_ticks of them; lo == hi is widened).
// log_ticks: powers of ten covering [lo, hi] (lo, hi > 0), every k-th decade when
// there are more than max_ticks.
std::vector<double> nice_ticks(double lo, double hi, int max_ticks = 7);
std::vector<double> log_ticks(double lo, double hi, int max_ticks = 9);

// Escapes & < > " ' for HTML and SVG text and attribute values.
std::string escape_html(std::string_view text);

struct Table {
    std::vector<std::string> header;
    std::vector<std::vector<std::string>> rows;
};

struct Figure {
    std::filesystem::path file;  // PNG, relative to the output directory's root
    std::string caption;
};

class ReportSection {
public:
    explicit ReportSection(std::string title) : title_(std::move(title)) {}

    const std::string& title() const { return title_; }
    void set_title(std::string title) { title_ = std::move(title); }
    void paragraph(std::string text) { blocks_.emplace_back(Paragraph{std::move(text)}); }
    void table(Table t) { blocks_.emplace_back(std::move(t)); }
    // A row of figures shown side by side.
    void figures(std::vector<Figure> row) { blocks_.emplace_back(std::move(row)); }
    void plot(Plot p) { blocks_.emplace_back(std::move(p)); }
    // This section's machine-readable results (metrics, parameters, timings).
    Json& data() { return data_; }
    const Json& data() const { return data_; }

    struct Paragraph {
        std::string text;
    };
    using Block = std::variant<Paragraph, Table, std::vector<Figure>, Plot>;
    const std::vector<Block>& blocks() const { return blocks_; }

private:
    std::string title_;
    std::vector<Block> blocks_;
    Json data_ = Json::object();
};

class Report {
public:
    explicit Report(std::string title);  // stamps created_utc with the current time

    const std::string& title() const { return title_; }

    // Top-level fields of report.json beside the generated ones ("title",
    // "compdisp_version", "created_utc", "sections"): e.g. "command", "display".
    Json& meta() { return meta_; }
    const Json& meta() const { return meta_; }
    // ISO 8601 UTC time ("2024-05-01T12:34:56Z") shown in both files.
    const std::string& created_utc() const { return created_utc_; }
    void set_created_utc(std::string iso8601) { created_utc_ = std::move(iso8601); }
    ReportSection& add_section(std::string title);
    const std::deque<ReportSection>& sections() const { return sections_; }

    // The report.json document.
    Json to_json() const;
    // The report.html page; figure files are read from below `root`.
    std::string to_html(const std::filesystem::path& root) const;
    // Writes root/report.json and root/report.html (atomically).
    void write(const std::filesystem::path& root) const;

private:
    std::string title_;
    std::string created_utc_;
    Json meta_ = Json::object();
    std::deque<ReportSection> sections_;  // deque: add_section references stay valid
};

// Formats a number for a table cell with `digits` significant digits.
std::string format_number(double v, int digits = 4);

}  // namespace compdisp
