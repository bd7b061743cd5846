# Hand build of the gran/hertz/viscoelastic plugin (the package's install step does this automatically).
#
#   cmake -S custom_pair -B build/plugin -DCMAKE_CXX_COMPILER=$(python -c 'import sys,os;print(os.path.dirname(sys.executable))')/mpicxx
#   cmake --build build/plugin
#
# LAMMPS_DIR: folder with include/lammps/ and liblammps.so.0 (default: the lammps wheel of the python on PATH).
# The wheel's LAMMPSConfig.cmake cannot be used with find_package(LAMMPS), so liblammps is imported by hand.
cmake_minimum_required(VERSION 3.16)
project(gran_hertz_viscoelastic_plugin CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

if(NOT LAMMPS_DIR)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  execute_process(
    COMMAND ${Python3_EXECUTABLE} -c "import importlib.util as u; print(list(u.find_spec('lammps').submodule_search_locations)[0])"
    OUTPUT_VARIABLE LAMMPS_DIR OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
endif()
set(LAMMPS_VERSION "22 Jul 2025" CACHE STRING "LAMMPS version string the plugin is built for")

add_library(lammps_shared SHARED IMPORTED)
set_target_properties(lammps_shared PROPERTIES
  IMPORTED_LOCATION ${LAMMPS_DIR}/liblammps.so.0
  INTERFACE_INCLUDE_DIRECTORIES ${LAMMPS_DIR}/include/lammps
  INTERFACE_COMPILE_DEFINITIONS LAMMPS_SMALLBIG)

add_library(gran_hertz_viscoelasticplugin MODULE
  plugin.cpp pair_gran_hertz_viscoelastic.cpp fix_wall_hertz_viscoelastic.cpp fix_shaker_integrate.cpp
  flat_walls.cpp contact_coefficients.cpp)
target_compile_definitions(gran_hertz_viscoelasticplugin PRIVATE LAMMPS_VERSION="${LAMMPS_VERSION}")
target_compile_options(gran_hertz_viscoelasticplugin PRIVATE -O3 -fno-math-errno)
target_link_libraries(gran_hertz_viscoelasticplugin PRIVATE lammps_shared)
set_target_properties(gran_hertz_viscoelasticplugin PROPERTIES PREFIX "" SUFFIX ".so"
  BUILD_RPATH ${LAMMPS_DIR} INSTALL_RPATH ${LAMMPS_DIR})
