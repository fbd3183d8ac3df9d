// The parts of the rotkit Python module, one per library.
#pragma once

#include <pybind11/pybind11.h>

namespace rotkit {
namespace python {

void bind_core(pybind11::module_& m);
void bind_average(pybind11::module_& m);
void bind_estimate(pybind11::module_& m);
void bind_data(pybind11::module_& m);
void bind_evaluate(pybind11::module_& m);
void bind_graph(pybind11::module_& m);
void bind_rotation(pybind11::module_& m);
void bind_rotation_ops(pybind11::module_& m);
void bind_register(pybind11::module_& m);

}  // namespace python
}  // namespace rotkit
