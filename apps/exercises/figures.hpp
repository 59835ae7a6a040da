#pragma once
// The figures of the exercises (plantkit-exercises --plots DIR): for a linearisation, its
// pole-zero map, the step responses of its transfer functions and the nonlinear plant beside
// it; for a model, a simulation of it. Built with the programs' figure builders, PNG.

#include <functional>
#include <string>
#include <vector>

#include "common/figures.hpp"
#include "common/report.hpp"
#include "common/time_report.hpp"
#include "exercises/exercises.hpp"
#include "plantkit/compare.hpp"
#include "plantkit/linearize.hpp"
#include "plantkit/simulate.hpp"
#include "plantkit/time_response.hpp"
#include "plantkit/transfer_function.hpp"

namespace plantkit::apps {

/// "exercise_1_4_step.png" for exercise "1.4" and the figure "step".
std::string figure_file(const std::string& id, const std::string& what);

/// Draws the three figures of a linearisation at `where` (its description): pole-zero map, the
/// step responses and the comparison of the nonlinear plant and the linear model from the
/// perturbation (dx0, du) over [0, t_end].
template <ParametrizedPlant P>
std::function<std::vector<ExerciseFigure>(const std::string&)> model_figures(const std::string& id, const P& plant,
                                                                            const LinearModelOf<P>& model, const std::string& where,
                                                                            const typename P::State& dx0,
                                                                            const typename P::Input& du, double t_end) {
  return [=](const std::string& dir) {
    const StateSpace sys(model);
    const std::vector<ChannelNames> channels = channel_names<P>();
    const std::string head = std::string(P::name) + " " + where;
    std::vector<ExerciseFigure> out;

    const std::string pz = figure_file(id, "pzmap");
    write_plot(pzmap_figure(head + ": poles and zeros", channels, transfer_functions(sys), 0.0), dir + "/" + pz);
    out.push_back({pz, "Poles (x) and zeros (o) of each transfer function; a cancelled mode is a grey x under a grey o."});

    const std::vector<double> t = response_times(sys, 500);
    const TimeResponse r = step_response(sys, t);
    std::vector<Eigen::RowVectorXd> rows;
    std::vector<std::optional<StepInfo>> step_infos;
    for (Eigen::Index i = 0; i < sys.ny(); ++i) {
      for (Eigen::Index j = 0; j < sys.nu(); ++j) {
        rows.push_back(r.y[static_cast<std::size_t>(j)].row(i));
        step_infos.push_back(step_info_if_any(sys.channel(i, j)));
      }
    }
    const std::string st = figure_file(id, "step");
    write_plot(time_figure(head + ": unit-step responses of the linear model", t, channels, rows, step_infos, false), dir + "/" + st);
    out.push_back({st, "Exact unit-step responses of the transfer functions (matrix exponential)."});

    std::vector<double> tc;
    for (int k = 0; k <= 200; ++k) tc.push_back(t_end * k / 200.0);
    SimulationOptions o;
    o.rtol = 1e-10;
    o.atol = 1e-12;
    const LinearComparison c = compare_linear(plant, model, dx0, du, tc, o);
    std::string perturbation;
    for (int i = 0; i < P::nx; ++i)
      if (dx0(i) != 0.0) perturbation += (perturbation.empty() ? "" : ", ") + std::string(P::states[static_cast<std::size_t>(i)].name) + "(0) + " + format_short(dx0(i));
    for (int j = 0; j < P::nu; ++j)
      if (du(j) != 0.0) perturbation += (perturbation.empty() ? "" : ", ") + std::string(P::inputs[static_cast<std::size_t>(j)].name) + " + " + format_short(du(j));
    const std::string cf = figure_file(id, "compare");
    write_plot(compare_figure(head + ": nonlinear plant and linear model, " + perturbation, c, infos(P::outputs)), dir + "/" + cf);
    out.push_back({cf, "The nonlinear plant (CVODE) and the linear model after the perturbation " + perturbation +
                           "; largest output deviation " + format_short(c.max_output_deviation.maxCoeff(), 3) + "."});
    return out;
  };
}

/// Draws a simulation of the nonlinear plant from x0 under a constant input u over [0, t_end].
template <ParametrizedPlant P>
std::function<std::vector<ExerciseFigure>(const std::string&)> simulation_figure(const std::string& id, const P& plant,
                                                                                const typename P::State& x0,
                                                                                const typename P::Input& u, double t_end,
                                                                                const std::string& caption) {
  return [=](const std::string& dir) {
    SimulationOptions o;
    o.rtol = 1e-10;
    o.atol = 1e-12;
    const Trajectory tr = simulate(plant, x0, constant_input<P>(u), output_times(0.0, t_end, t_end / 400.0), o);
    const std::string f = figure_file(id, "simulation");
    write_plot(trajectory_figure(std::string(P::name) + ": simulation from x0 = [" + text_values(x0, infos(P::states)) + "]", tr,
                                 infos(P::states), infos(P::inputs)),
               dir + "/" + f);
    return std::vector<ExerciseFigure>{{f, caption}};
  };
}

/// Both lists of figures, a's first.
inline std::function<std::vector<ExerciseFigure>(const std::string&)> both(std::function<std::vector<ExerciseFigure>(const std::string&)> a,
                                                                            std::function<std::vector<ExerciseFigure>(const std::string&)> b) {
  return [a = std::move(a), b = std::move(b)](const std::string& dir) {
    std::vector<ExerciseFigure> out = a(dir);
    for (auto& f : b(dir)) out.push_back(std::move(f));
    return out;
  };
}

/// Writes every exercise's figures into `dir` (created if needed) and DIR/index.md, which shows
/// them with the exercise texts. @throws UsageError if gnuplot is absent or `dir` cannot be made.
void write_exercise_figures(const std::vector<Exercise>& exercises, const std::string& dir);

}  // namespace plantkit::apps
