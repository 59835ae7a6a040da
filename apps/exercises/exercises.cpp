// The exercises of the seed notes (shared/seed), in order, answered from the models: every
// number is computed here from the plant classes.

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "exercises/exercises.hpp"
#include "exercises/figures.hpp"

#include "common/cli.hpp"
#include "exercises/operating_points.hpp"
#include "common/report.hpp"
#include "plantkit/plantkit.hpp"

namespace plantkit::apps {

std::string section(const Exercise& e) {
  std::string out = "== Exercise " + e.id + ": " + e.title + " ==\n" + e.question + "\n";
  if (!e.equations.empty()) {
    out += "equations of motion (as implemented):\n";
    for (const auto& eq : e.equations) out += "  " + eq + "\n";
  }
  return out + e.text + "\n";
}

Json exercise_json(const Exercise& e) {
  Json j;
  j["id"] = e.id;
  j["title"] = e.title;
  j["question"] = e.question;
  j["equations"] = e.equations;
  for (const auto& [k, v] : e.json.items()) j[k] = v;
  return j;
}

namespace {

/// The plant's equations of motion as implemented (stated once, in its class), then `more`.
template <class P>
std::vector<std::string> equation_lines(std::vector<std::string> more = {}) {
  std::vector<std::string> out(P::equations.begin(), P::equations.end());
  out.insert(out.end(), more.begin(), more.end());
  return out;
}

/// An equilibrium found by trim, with its verdict.
template <DoublePlant P>
struct Equilibrium {
  std::string name;
  TrimResult<P> point;
  typename P::State residual;  // f at the point
  StabilityReport stab;
};

template <ParametrizedPlant P>
Equilibrium<P> find_equilibrium(const P& plant, std::string name, const TrimSpec<P>& spec) {
  const auto t = trim(plant, spec);
  const auto model = linearize(plant, t.x, t.u);
  return {std::move(name), t, model.residual, stability(model)};
}

template <ParametrizedPlant P>
void add_equilibria(Exercise& e, const std::vector<Equilibrium<P>>& eqs) {
  Json list = Json::array();
  e.text += "equilibria (found by trim, then linearised):\n";
  for (const auto& q : eqs) {
    e.text += "  " + q.name + ": x = [" + text_values(q.point.x, infos(P::states)) + "], u = [" +
              text_values(q.point.u, infos(P::inputs)) + "], max |f| = " + format_short(q.point.residual_norm) +
              "\n    " + std::string(to_string(q.stab.verdict)) + ": " + q.stab.reason + "\n";
    Json j;
    j["name"] = q.name;
    j["x"] = json_vector(q.point.x);
    j["u"] = json_vector(q.point.u);
    j["residual"] = json_vector(q.residual);
    j["eigenvalues"] = json_complex(q.stab.eigenvalues);
    j["stability"] = std::string(to_string(q.stab.verdict));
    list.push_back(j);
  }
  e.json["equilibria"] = list;
}

Exercise dc_motor_1_1() {
  const DcMotor<> plant;
  const auto& p = plant.params();
  const auto op = exercise_point(plant);
  const auto model = linearize(plant, op.x0, op.u0);
  const Analysis a = analyze(StateSpace(model));
  const std::vector<std::string> names{"G_theta", "G_omega"};
  Exercise e{"1.1", "DC motor",
             "Model the armature-driven DC motor (input V, outputs theta and omega) in state space "
             "and find its transfer functions theta/V and omega/V.",
             equation_lines<DcMotor<>>(),
             "",
             Json::object()};
  e.text = linearization_text(plant, model, a, names);
  // The motor is linear: the characteristic polynomial is s ((J s + b)(L s + R) + K^2) / (J L).
  const Eigen::VectorXd cp = characteristic_polynomial(model.A);
  e.text += "characteristic polynomial det(sI - A) = " + format_polynomial(cp) + "\n  (= s ((J s + b)(L s + R) + K^2) / (J L), with (J R + b L)/(J L) = " +
            format_short((p.J * p.R + p.b * p.L) / (p.J * p.L)) + ", (b R + K^2)/(J L) = " +
            format_short((p.b * p.R + p.K * p.K) / (p.J * p.L)) + ")\n";
  // The notes' closed forms, evaluated from the parameters (the tests compare them with G).
  const Eigen::Vector3d q(p.J * p.L, p.J * p.R + p.b * p.L, p.b * p.R + p.K * p.K);  // (L s + R)(J s + b) + K^2
  e.text += "closed forms: G_theta = K / (s ((L s + R)(J s + b) + K^2)) = " + format_short(p.K) + " / (s (" +
            format_polynomial(q) + ")), G_omega = K / ((L s + R)(J s + b) + K^2) = " + format_short(p.K) + " / (" +
            format_polynomial(q) + ")\n";
  e.json["linearization"] = linearization_json(plant, model, a, names);
  e.json["characteristic_polynomial"] = json_vector(cp);
  DcMotor<>::Input du;
  du << 1.0;
  e.figures = model_figures(e.id, plant, model, "at rest", DcMotor<>::State::Zero(), du, 2.0);
  return e;
}

Exercise cart_pendulum_1_2() {
  const CartPendulum<> plant;
  Exercise e{"1.2", "Inverted pendulum on a cart",
             "Derive the equations of motion of the pendulum on a cart (input force u, outputs theta "
             "and x) by Newton's and by Lagrange's method.",
             equation_lines<CartPendulum<>>({"Newton (free bodies of cart and mass) and Lagrange (L = T - V) give the same f: tested"}),
             parameters_text<CartPendulum<>>(plant.params()),
             Json::object()};
  e.json["parameters"] = parameters_json<CartPendulum<>>(plant.params());
  // Equilibria at u = 0, rest, x = 0: solve for theta from a guess on each side.
  const auto at = [](double theta_guess) {
    TrimSpec<CartPendulum<>> s;
    s.x << theta_guess, 0.0, 0.0, 0.0;
    s.x_fixed = {false, true, true, true};
    s.u_fixed = {true};
    return s;
  };
  add_equilibria<CartPendulum<>>(e, {find_equilibrium(plant, "upright (guess theta = 0.3)", at(0.3)),
                                     find_equilibrium(plant, "hanging (guess theta = 2.8)", at(2.8))});
  e.text += "  (any cart position x is an equilibrium too: the model does not depend on x; the double\n"
            "   eigenvalue 0 of the cart's position and velocity makes even the hanging rest unstable)\n";
  CartPendulum<>::State hanging, dx0, fall;
  hanging << std::numbers::pi, 0.0, 0.0, 0.0;
  dx0 << 0.3, 0.0, 0.0, 0.0;
  fall << 0.1, 0.0, 0.0, 0.0;
  e.figures = both(simulation_figure(e.id, plant, fall, CartPendulum<>::Input::Zero(), 3.0,
                                     "The pendulum released at rest 0.1 rad from upright (u = 0): it falls and swings about the hanging rest."),
                   model_figures(e.id, plant, linearize(plant, hanging, CartPendulum<>::Input::Zero()), "hanging at rest", dx0,
                                 CartPendulum<>::Input::Zero(), 5.0));
  return e;
}

Exercise manipulator_1_3() {
  const Manipulator<> plant;
  const auto& p = plant.params();
  Exercise e{"1.3", "Single-link manipulator with a load",
             "Derive the equation of motion of the link (input joint torque u, output theta) with "
             "Lagrange's method, friction through the dissipation function D = B theta'^2 / 2.",
             equation_lines<Manipulator<>>(),
             parameters_text<Manipulator<>>(p),
             Json::object()};
  e.text += "inertia M lc^2 + m l^2 = " + format_short(p.inertia()) + " kg m^2, gravity moment (M lc + m l) g = " +
            format_short(p.first_moment() * p.g) + " N m (the largest torque that can hold the link at rest)\n";
  e.json["parameters"] = parameters_json<Manipulator<>>(p);
  e.json["inertia"] = p.inertia();
  const auto at = [](double theta_guess) {
    TrimSpec<Manipulator<>> s;
    s.x << theta_guess, 0.0;
    s.x_fixed = {false, true};
    s.u_fixed = {true};
    return s;
  };
  add_equilibria<Manipulator<>>(e, {find_equilibrium(plant, "up (u = 0, guess theta = 1)", at(1.0)),
                                    find_equilibrium(plant, "down (u = 0, guess theta = -1)", at(-1.0))});
  e.text += "  with a torque u the link rests where u = (M lc + m l) g cos(theta); see exercise 1.5\n";
  Manipulator<>::State down, dx0, horizontal;
  down << -std::numbers::pi / 2, 0.0;
  dx0 << 0.3, 0.0;
  horizontal << 0.0, 0.0;
  e.figures = both(simulation_figure(e.id, plant, horizontal, Manipulator<>::Input::Zero(), 10.0,
                                     "The link released at rest from the horizontal (u = 0): it swings down and settles by friction."),
                   model_figures(e.id, plant, linearize(plant, down, Manipulator<>::Input::Zero()), "hanging down at rest", dx0,
                                 Manipulator<>::Input::Zero(), 10.0));
  return e;
}

Exercise cart_pendulum_1_4() {
  const CartPendulum<> plant;
  const auto& p = plant.params();
  const auto op = exercise_point(plant);
  const auto model = linearize(plant, op.x0, op.u0);
  const Analysis a = analyze(StateSpace(model));
  const std::vector<std::string> names{"F1", "F2"};
  Exercise e{"1.4", "Linearisation of the inverted pendulum on a cart",
             "Linearise the model of exercise 1.2 at the upright equilibrium x = 0, u = 0, find "
             "A, B, C, D and the transfer functions F1 = theta/u and F2 = x/u.",
             {},
             linearization_text(plant, model, a, names),
             Json::object()};
  e.text += "closed forms: A21 = (M + m) g / (M l) = " + format_short((p.M + p.m) * p.g / (p.M * p.l)) +
            ", A41 = -m g / M = " + format_short(-p.m * p.g / p.M) + ", B2 = -1 / (M l) = " + format_short(-1.0 / (p.M * p.l)) +
            ", B4 = 1 / M = " + format_short(1.0 / p.M) + "\n";
  const double a21 = (p.M + p.m) * p.g / (p.M * p.l);
  e.text += "  F1 = -(1/(M l)) / (s^2 - (M + m) g/(M l)) = " + format_short(-1.0 / (p.M * p.l)) + " / (s^2 - " + format_short(a21) +
            "): second order, the cart's double pole at 0 cancels (unobservable from theta)\n";
  e.text += "  F2 = (s^2 - g/l) / (M s^2 (s^2 - (M + m) g/(M l))) = (" +
            format_polynomial(Eigen::Vector3d(1.0 / p.M, 0.0, -p.g / (p.l * p.M))) + ") / (s^2 (s^2 - " + format_short(a21) +
            ")): two real zeros +-sqrt(g/l) = +-" +
            format_short(std::sqrt(p.g / p.l)) + "\n";
  e.json["linearization"] = linearization_json(plant, model, a, names);
  CartPendulum<>::State dx0;
  dx0 << 0.1, 0.0, 0.0, 0.0;
  e.figures = model_figures(e.id, plant, model, "upright", dx0, CartPendulum<>::Input::Zero(), 1.0);
  return e;
}

Exercise manipulator_1_5() {
  const Manipulator<> plant;
  const auto op = exercise_point(plant);
  const auto model = linearize(plant, op.x0, op.u0);
  const Analysis a = analyze(StateSpace(model));
  const std::vector<std::string> names{"G_p"};
  const Eigen::VectorXd cp = characteristic_polynomial(model.A);
  Exercise e{"1.5", "Linearisation of the manipulator",
             "Find the input u0 that holds the link at rest at theta_bar = pi/4, linearise there, find "
             "the transfer function G_p = theta/u and judge the stability of the linear model.",
             {},
             "u0 = " + format_short(op.u0(0)) + " N m holds the link at rest at theta_bar = pi/4 (found by trim)\n" +
                 linearization_text(plant, model, a, names),
             Json::object()};
  e.text += "characteristic polynomial det(sI - A) = " + format_polynomial(cp) + "\n";
  e.text += cp(2) < 0 ? "  its constant term is negative, so it has one positive real root: unstable\n"
                       : "  its constant term is not negative\n";
  e.text += "  (B acts on the deviation u - u0: u0 shifts the input and never enters B)\n";
  // The notes' printed numbers follow from M = 3.5, m = 0.6, not from the stated 3.52, 0.66.
  ManipulatorParams notes;
  notes.M = 3.5;
  notes.m = 0.6;
  const Manipulator<> plant_notes(notes);
  const auto op_notes = exercise_point(plant_notes);
  const auto model_notes = linearize(plant_notes, op_notes.x0, op_notes.u0);
  const TransferFunction gp_notes = transfer_function(StateSpace(model_notes), 0, 0);
  e.text += "with M = 3.5, m = 0.6 (the values the notes' numbers match): u0 = " + format_short(op_notes.u0(0)) +
            ", A21 = " + format_short(model_notes.A(1, 0)) + ", A22 = " + format_short(model_notes.A(1, 1)) +
            ", B2 = " + format_short(model_notes.B(1, 0)) + ", G_p = " + format_short(gp_notes.gain) + " / (" +
            format_polynomial(gp_notes.den) + ")\n";
  e.json["linearization"] = linearization_json(plant, model, a, names);
  e.json["characteristic_polynomial"] = json_vector(cp);
  Manipulator<>::State dx0;
  dx0 << 0.1, 0.0;
  e.figures = model_figures(e.id, plant, model, "at rest at theta_bar = pi/4", dx0, Manipulator<>::Input::Zero(), 10.0);
  return e;
}

}  // namespace

std::vector<Exercise> all_exercises() {
  return {dc_motor_1_1(), cart_pendulum_1_2(), manipulator_1_3(), cart_pendulum_1_4(), manipulator_1_5()};
}

}  // namespace plantkit::apps
