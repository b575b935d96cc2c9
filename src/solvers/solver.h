// What every iterative solver shares (DESIGN §4, after Eigen's
// IterativeSolverBase): an iteration count and tolerance, a progress callback,
// and after solve() the iterations run, the error history and a status.
#pragma once

#include <functional>
#include <span>
#include <string>
#include <vector>

#include "core/progress.h"

namespace compdisp::solvers {

enum class SolveStatus {
    not_run,         // solve() has not been called
    converged,       // the error improved by less than the tolerance in one iteration
    max_iterations,  // ran the requested number of iterations
};
std::string to_string(SolveStatus s);

// Scores an iterate: returns a PSNR in dB (higher is better). Solvers call it on
// the initial guess and after every iteration when set.
using ErrorMetric = std::function<double(std::span<const float> x)>;

struct SolveSettings {
    int max_iterations = 15;
    double tolerance_db = 0.0;  // stop when one iteration gains less than this (0: never stop early)
    ProgressCallback progress;  // called after every iteration with iteration / max_iterations
    std::string stage = "solve";  // the progress stage name
    ErrorMetric error_metric;   // when empty, the solver's own residual PSNR (see error_peak)
    double error_peak = 1.0;    // peak value of the solver's own residual PSNR
};

// 10·log10(peak² · rows / sum_squares); +inf for a zero residual.
double residual_psnr(double sum_squares, double rows, double peak);

class IterativeSolver {
public:
    void set_settings(SolveSettings s) { settings_ = std::move(s); }
    const SolveSettings& settings() const { return settings_; }
    int iterations() const { return iterations_; }
    // PSNR (dB) of the initial guess and of the iterate after each iteration:
    // iterations() + 1 entries.
    const std::vector<double>& error() const { return error_; }
    SolveStatus status() const { return status_; }

protected:
    void begin() {
        iterations_ = 0;
        error_.clear();
        status_ = SolveStatus::not_run;
    }
    // Records the error of the iterate after `iteration` iterations and reports
    // progress; returns true when the solver should stop.
    bool record(int iteration, double psnr_db);

    SolveSettings settings_;
    int iterations_ = 0;
    std::vector<double> error_;
    SolveStatus status_ = SolveStatus::not_run;
};

}  // namespace compdisp::solvers
