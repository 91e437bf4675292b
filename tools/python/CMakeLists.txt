# The Python module `paplan` (paplan_module.cc): build/python/paplan*.so, importable with
# PYTHONPATH=build/python. NO_EXTRAS: no link-time optimisation (the libraries it links are
# built without it) and no stripping.
pybind11_add_module(paplan_python NO_EXTRAS paplan_module.cc)
set_target_properties(paplan_python PROPERTIES
  OUTPUT_NAME paplan
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_link_libraries(paplan_python PRIVATE paplan_cli paplan::scheduler paplan_sim opencv_core paplan_warnings)
