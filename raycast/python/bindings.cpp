// vrquad._core: the Python bindings (pybind11). The package vrquad re-exports everything here;
// vrquad/__init__.pyi documents the signatures for editors, the docstrings below the conventions.
//
// Every long computation runs with the GIL released. render, exact_image and verify run on a
// worker thread while the calling thread polls for signals every 50 ms, so Ctrl-C stops them
// (parallel.hpp's CancelScope: the rows in flight finish, then KeyboardInterrupt is raised).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <future>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <vrquad/quadrature/composition.hpp>
#include <vrquad/quadrature/convergence.hpp>
#include <vrquad/quadrature/order_fit.hpp>
#include <vrquad/raycast/cast/render.hpp>
#include <vrquad/raycast/exact/exact.hpp>
#include <vrquad/raycast/io/scene_file.hpp>
#include <vrquad/raycast/parallel.hpp>
#include <vrquad/raycast/verify/verify.hpp>

#include "integrate.hpp"

namespace py = pybind11;

namespace vrquad::python {
namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

// f() on a worker thread, the GIL released; Ctrl-C (any signal whose handler raises) sets the
// worker's cancel flag, and the handler's exception is raised once the worker has stopped.
template <class F>
auto interruptible(F&& f) -> decltype(f()) {
  std::atomic<bool> cancel{false};
  bool interrupted = false;
  std::future<decltype(f())> result;
  {
    py::gil_scoped_release nogil;
    result = std::async(std::launch::async, [&] {
      const CancelScope scope(&cancel);
      return f();
    });
    while (result.wait_for(std::chrono::milliseconds(50)) != std::future_status::ready) {
      py::gil_scoped_acquire gil;
      if (PyErr_CheckSignals() != 0) {
        interrupted = true;
        cancel = true;
        break;
      }
    }
    result.wait();
  }
  if (interrupted) throw py::error_already_set();
  return result.get();
}

// An image as a numpy array of shape (height, width, 4), owning the image's storage.
py::array to_numpy(Image image) {
  auto* data = new std::vector<double>(std::move(image.data));
  py::capsule owner(data, [](void* p) { delete static_cast<std::vector<double>*>(p); });
  return Array(std::vector<py::ssize_t>{py::ssize_t(image.height), py::ssize_t(image.width), 4}, data->data(), owner);
}

// A scene given as a dict in the scene-file schema (raycast/README.md) or as a path to a scene
// file. numpy values in a dict (arrays, numpy scalars) are taken as their lists and numbers.
Scene to_scene(py::handle scene, const std::string& base_dir) {
  if (py::isinstance<py::dict>(scene)) {
    const py::object as_json = py::cpp_function([](py::handle value) -> py::object {
      if (py::hasattr(value, "tolist")) return value.attr("tolist")();
      throw py::type_error("scene: a value of type " + std::string(py::str(value.get_type().attr("__name__"))) +
                           " is not one a scene holds (numbers, strings, lists, dicts, booleans)");
    });
    const std::string text =
        py::str(py::module_::import("json").attr("dumps")(scene, py::arg("default") = as_json, py::arg("allow_nan") = false));
    return scene_from_json(nlohmann::json::parse(text), base_dir);
  }
  if (py::isinstance<py::str>(scene) || py::hasattr(scene, "__fspath__"))
    return load_scene(std::string(py::str(py::module_::import("os").attr("fspath")(scene))));
  throw py::type_error("scene: expected a dict in the scene-file schema or the path of a scene file");
}

// --- integrate_vri's inputs: s(l), tau(s), C(s) as callables, samples or tables. ---

bool is_number(py::handle v) { return py::isinstance<py::float_>(v) || py::isinstance<py::int_>(v); }

// A transfer function of s: a number (constant), a callable (vectorized: an array of s in, an
// array of values out), or a table (x, y) interpolated linearly, constant beyond its ends.
struct Input {
  std::string name;
  py::object callable{};  // null unless batched
  Lookup lookup = Lookup::batched();
  bool non_negative = false;
};

void make_input(Input& in, py::handle v) {
  if (PyCallable_Check(v.ptr())) {
    in.callable = py::reinterpret_borrow<py::object>(v);
    return;
  }
  if (is_number(v)) {
    const double value = v.cast<double>();
    if (in.non_negative && value < 0) throw py::value_error(in.name + ": must be >= 0 (an extinction per unit length)");
    in.lookup = Lookup::direct(TransferFunction::constant(value));
  } else {
    const Array table = Array::ensure(v);
    if (!table || table.ndim() != 2 || table.shape(0) != 2 || table.shape(1) < 1)
      throw py::type_error(in.name + ": expected a number, a vectorized callable or a table (x, y) of shape (2, m)");
    const auto t = table.unchecked<2>();
    std::vector<double> x(std::size_t(t.shape(1))), y(x.size());
    for (std::size_t k = 0; k < x.size(); ++k) {
      x[k] = t(0, k), y[k] = t(1, k);
      if (in.non_negative && y[k] < 0) throw py::value_error(in.name + ": table value " + to_text(y[k]) + " < 0 (an extinction must be >= 0)");
    }
    in.lookup = Lookup::direct(TransferFunction::piecewise_linear(std::move(x), std::move(y)));
  }
}

// Calls a batched input's callable on every argument the last pass lacked.
void evaluate(Input& in) {
  const std::vector<double>& at = in.lookup.missing();
  const Array args(py::ssize_t(at.size()), at.data());
  const Array out = Array::ensure(in.callable(args));
  if (!out) throw py::type_error(in.name + ": the callable must return an array of numbers");
  if (out.size() != args.size() && out.size() != 1)
    throw py::value_error(in.name + ": the callable returned " + std::to_string(out.size()) + " values for " +
                          std::to_string(args.size()) + " arguments (it is called with an array and must return one of "
                          "the same length)");
  std::vector<double> values(at.size());
  for (std::size_t k = 0; k < at.size(); ++k) {
    values[k] = out.data()[out.size() == 1 ? 0 : k];
    if (!std::isfinite(values[k]) || (in.non_negative && values[k] < 0))
      throw py::value_error(in.name + ": the callable returned " + to_text(values[k]) + " at " + to_text(at[k]) +
                            (in.non_negative ? " (an extinction must be finite and >= 0)" : " (values must be finite)"));
  }
  in.lookup.fill(values);
}

struct IntegrateResult {
  VriResult<double> vri;
  std::size_t passes = 0;
  py::dict evaluations;  // per callable input, how many arguments it was called on
};

IntegrateResult integrate_ray(const std::string& composition, double length, std::size_t n, py::object scalar,
                              py::object tau, py::object color, std::uint64_t seed, std::uint64_t stream,
                              std::optional<bool> scalar_is_linear) {
  const Composition c = parse_composition(composition);
  if (!(std::isfinite(length) && length >= 0)) throw py::value_error("length: must be finite and >= 0");
  if (n == 0) throw py::value_error("n: at least one step");
  Input s{"scalar", {}, Lookup::batched(), false}, t{"tau", {}, Lookup::batched(), true}, e{"color", {}, Lookup::batched(), false};
  bool linear = false;
  if (scalar.is_none()) {
    s.lookup = Lookup::direct(TransferFunction::identity());  // s = l
    linear = true;
  } else if (PyCallable_Check(scalar.ptr()) || is_number(scalar)) {
    make_input(s, scalar);
    linear = is_number(scalar);
  } else {
    // Samples of s at l_j = length j / (m - 1), interpolated linearly between them.
    const Array samples = Array::ensure(scalar);
    if (!samples || samples.ndim() != 1 || samples.size() < 2)
      throw py::type_error("scalar: expected None (s = l), a number, a vectorized callable of l or an array of m >= 2 "
                           "samples at l_j = length j / (m - 1)");
    std::vector<double> x(std::size_t(samples.size())), y(samples.data(), samples.data() + samples.size());
    for (std::size_t j = 0; j < x.size(); ++j) x[j] = length * double(j) / double(x.size() - 1);
    s.lookup = Lookup::direct(TransferFunction::piecewise_linear(std::move(x), std::move(y)));
    linear = samples.size() == 2;
  }
  make_input(t, tau);
  make_input(e, color);
  const BatchedRay ray{length, &s.lookup, &t.lookup, &e.lookup, scalar_is_linear.value_or(linear)};
  // With every input a callable, a rule of rules.hpp needs five passes at most: s at the outer
  // nodes, tau and C there, then (once C tau is known not to vanish) s at the inner rule's nodes
  // inside steps, tau there, and the pass that finds everything (batched_ray.hpp). 16 leaves room.
  constexpr std::size_t max_passes = 16;
  for (std::size_t pass = 1;; ++pass) {
    IntegrateResult r;
    {
      py::gil_scoped_release nogil;
      r.vri = integrate(c, ray, n, seed, stream);
    }
    bool complete = true;
    for (Input* in : {&s, &t, &e})
      if (!in->lookup.missing().empty()) {
        complete = false;
        evaluate(*in);
      }
    if (complete) {
      r.passes = pass;
      for (Input* in : {&s, &t, &e})
        if (in->callable) r.evaluations[in->name.c_str()] = in->lookup.evaluations();
      return r;
    }
    if (pass == max_passes)
      throw std::runtime_error("integrate_vri: the rule still asked for new arguments after " + std::to_string(max_passes) +
                               " passes (its positions depend on the values)");
  }
}

py::dict verify_dict(const VerifyResult& v, Refine refine) {
  std::vector<double> r, step, error, seconds;
  for (const auto& level : v.levels)
    r.push_back(level.r), step.push_back(level.step), error.push_back(level.error), seconds.push_back(level.seconds);
  py::dict d;
  d["refine"] = to_string(refine);
  d["r"] = Array(py::ssize_t(r.size()), r.data());
  d["step"] = Array(py::ssize_t(step.size()), step.data());
  d["error"] = Array(py::ssize_t(error.size()), error.data());
  d["seconds"] = Array(py::ssize_t(seconds.size()), seconds.data());
  d["order"] = v.fit.order;
  d["log_intercept"] = v.fit.log_intercept;
  d["local_orders"] = v.fit.local_orders;
  d["fit_first"] = v.fit_first;
  d["fit_count"] = v.fit_count;
  d["expected"] = v.expected;
  d["passed"] = v.pass;
  d["verdict"] = v.verdict;
  d["failure"] = v.failure;
  if (v.over_seeds) {
    d["mean_order"] = v.over_seeds->mean_order;
    d["half_width"] = v.over_seeds->half_width;
  }
  return d;
}

std::vector<double> to_vector(const Array& a, const char* name) {
  if (a.ndim() != 1) throw py::value_error(std::string(name) + ": expected a one-dimensional array");
  return {a.data(), a.data() + a.size()};
}

template <class List>
py::dict facts_of() {
  py::dict out;
  for (std::size_t i = 0; i < PolicyChoice<List>::size; ++i) {
    const PolicyFacts f = PolicyChoice<List>::at(i).facts();
    out[py::str(std::string(f.name))] = f;
  }
  return out;
}

}  // namespace
}  // namespace vrquad::python

PYBIND11_MODULE(_core, m) {
  using namespace vrquad;
  using namespace vrquad::python;
  m.doc() = "vrquad: verification of volume rendering quadratures by discretization error analysis (Etiene et al.).";

  py::class_<PolicyFacts>(m, "PolicyFacts", "What a rule or transmittance states about itself (quadrature/rule.hpp).")
      .def_property_readonly("name", [](const PolicyFacts& f) { return std::string(f.name); })
      .def_readonly("order", &PolicyFacts::order, "order of accuracy k in the step d (inf: exact; -1: not stated)")
      .def_readonly("stochastic", &PolicyFacts::stochastic, "results depend on the seed")
      .def_readonly("exact_for_linear_scalar", &PolicyFacts::exact_for_linear_scalar,
                    "exact when s is linear along the ray (pre-integration)")
      .def_readonly("exact_degree", &PolicyFacts::exact_degree, "node rules: exact for polynomials up to this degree (-1: none)")
      .def("__repr__", [](const PolicyFacts& f) {
        return "PolicyFacts(" + std::string(f.name) + ", order=" + to_text(f.order) +
               (f.stochastic ? ", stochastic" : "") + (f.exact_for_linear_scalar ? ", exact for linear s" : "") + ")";
      });
  m.attr("rules") = facts_of<StepRules>();
  m.attr("transmittances") = facts_of<TransmittanceRules>();
  m.attr("summations") = facts_of<Summations>();

  m.def(
      "parse_composition", [](const std::string& text) { return to_string(parse_composition(text)); }, py::arg("composition"),
      "The composition 'inner/outer/transmittance[/summation]' in its canonical form; ValueError naming the bad part.");
  m.def(
      "expected_order",
      [](const std::string& composition, bool scalar_is_linear) {
        return dispatch(parse_composition(composition), [&]<class I, class O, class T, class S>(I, O, T, std::type_identity<S>) {
          return vrquad::expected_order<I, O, T>(scalar_is_linear);
        });
      },
      py::arg("composition"), py::arg("scalar_is_linear") = false,
      "k = min(k_inner, k_outer, k_transmittance) on a smooth ray (quadrature/convergence.hpp); inf when exact.");

  py::class_<IntegrateResult>(m, "VriResult", "One ray's VRI by a composition (quadrature/vri.hpp).")
      .def_property_readonly("intensity", [](const IntegrateResult& r) { return r.vri.intensity; }, "I of eq. (1)")
      .def_property_readonly("transmittance", [](const IntegrateResult& r) { return r.vri.transmittance; }, "T(D)")
      .def_property_readonly("optical_depth", [](const IntegrateResult& r) { return r.vri.optical_depth; },
                             "t(D) by the inner rule")
      .def_property_readonly("steps", [](const IntegrateResult& r) { return r.vri.steps; })
      .def_readonly("passes", &IntegrateResult::passes, "passes over the ray (callables are called once between two)")
      .def_readonly("evaluations", &IntegrateResult::evaluations, "per callable input, the number of arguments it was given")
      .def("__repr__", [](const IntegrateResult& r) {
        return "VriResult(intensity=" + to_text(r.vri.intensity) + ", transmittance=" + to_text(r.vri.transmittance) +
               ", optical_depth=" + to_text(r.vri.optical_depth) + ", steps=" + std::to_string(r.vri.steps) + ")";
      });
  m.def("integrate_vri", &integrate_ray, py::arg("composition"), py::arg("length"), py::arg("n"), py::kw_only(),
        py::arg("scalar") = py::none(), py::arg("tau"), py::arg("color"), py::arg("seed") = 0, py::arg("stream") = 0,
        py::arg("scalar_is_linear") = py::none(),
        R"(I of eq. (1) on [0, length] in n steps of d = length / n, by a composition 'inner/outer/transmittance'.

scalar: s(l): None (s = l), a number, a vectorized callable of l, or an array of m >= 2 samples at
        l_j = length j / (m - 1) interpolated linearly.
tau, color: functions of s: a number, a vectorized callable, or a table (x, y) of shape (2, m)
        interpolated linearly and constant beyond its ends. tau is extinction per unit of length.
A callable is called with a 1-D float64 array and returns one of the same length; it is called on
whole batches of the rule's own arguments, never once per sample (result.evaluations counts them).
seed, stream: stochastic rules' seed and ray stream (quadrature/random.hpp).
scalar_is_linear: tells pre-integration s is linear in l (default: True for s = l, a number or two samples).)");

  m.def(
      "render", [](const py::object& scene, const std::string& base_dir) {
        const Scene s = to_scene(scene, base_dir);
        return to_numpy(interruptible([&] { return vrquad::render(s); }));
      },
      py::arg("scene"), py::arg("base_dir") = ".",
      R"(The image of a scene (a dict in the scene-file schema of raycast/README.md, or a scene file's path)
as a float64 array of shape (height, width, 4): rows from the top, columns from the left, channels
R, G, B, A with A = 1 - T. Volume files in a dict are relative to base_dir. Bad scenes raise
ValueError naming the key (e.g. 'scene.image.width: ...'). Ctrl-C interrupts.)");
  m.def(
      "exact_image", [](const py::object& scene, const std::string& base_dir) {
        const Scene s = to_scene(scene, base_dir);
        return to_numpy(interruptible([&] { return vrquad::exact_image(s); }));
      },
      py::arg("scene"), py::arg("base_dir") = ".", "The known solution, pixel by pixel (raycast/exact/exact.hpp), as render's array.");
  m.def(
      "normalize_scene",
      [](const py::object& scene, const std::string& base_dir) {
        return py::module_::import("json").attr("loads")(scene_to_json(to_scene(scene, base_dir)).dump());
      },
      py::arg("scene"), py::arg("base_dir") = ".", "The scene validated, as a dict with every default filled in.");

  py::class_<OrderFit>(m, "OrderFit", "A least-squares fit log E = log beta + k log r (eqs. 39 and 49).")
      .def_readonly("order", &OrderFit::order, "k")
      .def_readonly("log_intercept", &OrderFit::log_intercept)
      .def_readonly("beta", &OrderFit::beta)
      .def_readonly("r_squared", &OrderFit::r_squared)
      .def_readonly("local_orders", &OrderFit::local_orders, "log(E_i+1 / E_i) / log(r_i+1 / r_i)")
      .def_readonly("levels", &OrderFit::levels)
      .def("__repr__", [](const OrderFit& f) { return "OrderFit(order=" + to_text(f.order) + ", levels=" + std::to_string(f.levels) + ")"; });
  m.def(
      "fit_order", [](const Array& r, const Array& error) { return fit_order(to_vector(r, "r"), to_vector(error, "error")); },
      py::arg("r"), py::arg("error"), "Eq. (39): the order k from errors E_i against a known solution at parameters r_i.");
  m.def(
      "fit_order_unknown_solution",
      [](const Array& r, const Array& differences) {
        return fit_order_unknown_solution(to_vector(r, "r"), to_vector(differences, "differences"));
      },
      py::arg("r"), py::arg("differences"),
      "Eq. (49): k from differences[i] = ||F_i+1 - F_i|| of solutions at r[i] and r[i+1] (len(r) = len(differences) + 1).");

  py::class_<VerifyLevel>(m, "VerifyLevel", "One level of a refinement.")
      .def_readonly("r", &VerifyLevel::r, "the refined parameter: d, the cell size or h")
      .def_readonly("step", &VerifyLevel::step, "d of this level")
      .def_readonly("width", &VerifyLevel::width)
      .def_readonly("height", &VerifyLevel::height)
      .def_readonly("error", &VerifyLevel::error, "E_i (eq. 38, or eq. 46's difference to the next level)")
      .def_readonly("seconds", &VerifyLevel::seconds)
      .def_property_readonly("image", [](const VerifyLevel& l) { return to_numpy(l.image); }, "the level's image (a copy)");
  struct Verified {
    VerifyResult result;
    Refine refine;
  };
  py::class_<Verified>(m, "VerifyResult", "Algorithm 1's outcome (raycast/verify/verify.hpp).")
      // The levels (and their images) are the result's, not copies: they live as long as it does.
      .def_property_readonly(
          "levels", [](const Verified& v) -> const std::vector<VerifyLevel>& { return v.result.levels; },
          py::return_value_policy::reference_internal)
      .def_property_readonly("fit", [](const Verified& v) { return v.result.fit; })
      .def_property_readonly("fit_first", [](const Verified& v) { return v.result.fit_first; })
      .def_property_readonly("fit_count", [](const Verified& v) { return v.result.fit_count; })
      .def_property_readonly("over_seeds_order", [](const Verified& v) -> py::object {
        if (!v.result.over_seeds) return py::none();
        return py::make_tuple(v.result.over_seeds->mean_order, v.result.over_seeds->half_width);
      }, "(mean k, half-width of its interval) over seeds, or None")
      .def_property_readonly("expected", [](const Verified& v) { return v.result.expected; })
      .def_property_readonly("passed", [](const Verified& v) { return v.result.pass; })
      .def_property_readonly("verdict", [](const Verified& v) { return v.result.verdict; })
      .def_property_readonly("failure", [](const Verified& v) { return v.result.failure; })
      .def("to_dict", [](const Verified& v) { return verify_dict(v.result, v.refine); },
           "levels as numpy arrays (r, step, error, seconds) and the fit's and verdict's numbers")
      .def("__repr__", [](const Verified& v) {
        return "VerifyResult(order=" + to_text(v.result.fit.order) + ", expected=" + to_text(v.result.expected) +
               ", passed=" + (v.result.pass ? "True" : "False") + ")";
      });
  m.def(
      "verify",
      [](const py::object& scene, const std::string& refine, std::size_t levels, const std::string& reference, bool all_channels,
         std::size_t fit_window, double floor, double tolerance, std::optional<double> expected, std::size_t seeds,
         double confidence, const std::string& base_dir) {
        VerifyOptions o;
        o.refine = parse_refine(refine);
        if (reference != "exact" && reference != "none")
          throw py::value_error("reference: expected 'exact' (eq. 38) or 'none' (eq. 46), got '" + reference + "'");
        o.known_solution = reference == "exact";
        o.levels = levels, o.all_channels = all_channels, o.fit_window = fit_window, o.floor = floor;
        o.tolerance = tolerance, o.expected = expected, o.seeds = seeds, o.confidence = confidence;
        const Scene s = to_scene(scene, base_dir);
        return Verified{interruptible([&] { return vrquad::verify(s, o); }), o.refine};
      },
      py::arg("scene"), py::arg("refine") = "step", py::kw_only(), py::arg("levels") = 8, py::arg("reference") = "exact",
      py::arg("all_channels") = false, py::arg("fit_window") = 4, py::arg("floor") = 1e-12, py::arg("tolerance") = 0.1,
      py::arg("expected") = py::none(), py::arg("seeds") = 1, py::arg("confidence") = 0.99, py::arg("base_dir") = ".",
      R"(Algorithm 1: refine 'step' (d halved), 'grid' (cell size halved, expected k = 0) or 'pixel' (h halved,
expected k = 1) over `levels` levels, fit the observed order over the finest fit_window levels above
`floor`, and compare it with the expected order (+- tolerance). reference 'exact' measures against the
known solution (eq. 38), 'none' between consecutive levels (eq. 46). Ctrl-C interrupts.)");
}
