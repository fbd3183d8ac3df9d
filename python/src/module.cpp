// rotkit._rotkit: the compiled module behind the `rotkit` Python package.
#include "bindings.h"
#include "rotkit/core/error.h"

PYBIND11_MODULE(_rotkit, m) {
  m.doc() = "rotkit: estimating and averaging 3D rotations (C++ core, Python bindings)";
  // InvalidInput is a ValueError; DegenerateInput (the answer is not unique)
  // and ParseError (FILE:LINE: what) are InvalidInputs. Registered base first: pybind11 tries the latest first.
  static pybind11::exception<rotkit::InvalidInput> invalid(m, "InvalidInput", PyExc_ValueError);
  static pybind11::exception<rotkit::DegenerateInput> degenerate(m, "DegenerateInput", invalid.ptr());
  static pybind11::exception<rotkit::ParseError> parse_error(m, "ParseError", invalid.ptr());
  pybind11::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const rotkit::DegenerateInput& e) {
      degenerate(e.what());
    } catch (const rotkit::ParseError& e) {
      parse_error(e.what());
    } catch (const rotkit::InvalidInput& e) {
      invalid(e.what());
    }
  });
  rotkit::python::bind_core(m);
  rotkit::python::bind_average(m);
  rotkit::python::bind_estimate(m);
  rotkit::python::bind_data(m);
  rotkit::python::bind_evaluate(m);
  rotkit::python::bind_graph(m);
  rotkit::python::bind_rotation(m);
  rotkit::python::bind_rotation_ops(m);
  rotkit::python::bind_register(m);
}
