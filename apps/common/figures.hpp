#pragma once
// The figures of the programs, built from data already computed for the reports (so that a
// plot shows exactly the numbers that --format csv and json print).

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "common/plot.hpp"
#include "common/report.hpp"
#include "plantkit/compare.hpp"
#include "plantkit/frequency.hpp"
#include "plantkit/simulation.hpp"
#include "plantkit/time_response.hpp"
#include "plantkit/transfer_function.hpp"

namespace plantkit::apps {

/// "theta [rad]", or "theta" without a unit.
std::string axis_label(std::string_view name, std::string_view unit);

/// Magnitude [dB] and phase [deg] against w (log), one curve per channel; each channel's margins
/// as a loop (u = -y) marked where they exist; the Nyquist frequency of a discrete model.
Figure bode_figure(const std::string& title, const std::vector<double>& w, const std::vector<ChannelNames>& channels,
                   const std::vector<Eigen::VectorXd>& db, const std::vector<Eigen::VectorXd>& deg,
                   const std::vector<std::optional<LoopMargins>>& margins, double sample_time);

/// Im G against Re G, w >= 0 solid and its mirror (w <= 0) dashed, the critical point -1 marked.
/// A curve that runs off far (an integrator) is shown within a window around the origin, and the
/// title says so.
Figure nyquist_figure(const std::string& title, const std::vector<ChannelNames>& channels,
                      const std::vector<Eigen::VectorXcd>& values);

/// One complex plane per channel: its poles (x), zeros (o) and cancelled modes (grey x and o on
/// top of each other: a pole cancelled by a zero); the unit circle of a discrete model.
Figure pzmap_figure(const std::string& title, const std::vector<ChannelNames>& channels,
                    const std::vector<TransferFunction>& tfs, double sample_time);

/// One panel per channel: the response against t; for a step, the steady state, the settling
/// time and the peak marked where they exist.
Figure time_figure(const std::string& title, const std::vector<double>& t, const std::vector<ChannelNames>& channels,
                   const std::vector<Eigen::RowVectorXd>& rows, const std::vector<std::optional<StepInfo>>& infos, bool impulse);

/// One panel per output: the nonlinear response solid, the linear model's dashed.
Figure compare_figure(const std::string& title, const LinearComparison& c, const std::vector<SignalInfo>& outputs);

/// One panel per state and one for the inputs, against t.
Figure trajectory_figure(const std::string& title, const Trajectory& tr, const std::vector<SignalInfo>& states,
                         const std::vector<SignalInfo>& inputs);

/// The initial states of a region-of-attraction sweep, coloured by outcome, in the plane of the
/// first two states that vary (one that varies: against the time of the outcome).
Figure roa_figure(const std::string& title, const std::vector<Eigen::VectorXd>& x0, const std::vector<std::string>& outcome,
                  const std::vector<double>& time, const std::vector<SignalInfo>& states);

}  // namespace plantkit::apps
