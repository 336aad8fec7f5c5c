cmake_minimum_required(VERSION 3.18)
project(ebcage_core LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Python 3.9 COMPONENTS Interpreter Development.Module REQUIRED)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT)
find_package(nanobind CONFIG REQUIRED)

# CGAL is header-only here; it brings GMP/MPFR.  TBB enables parallel insertion.
set(CGAL_DO_NOT_WARN_ABOUT_CMAKE_BUILD_TYPE TRUE)
find_package(CGAL REQUIRED)
find_package(TBB QUIET)
find_package(Threads REQUIRED)

nanobind_add_module(_core NB_STATIC
  src/core/module.cpp
  src/core/geometry.cpp
  src/core/partition.cpp
  src/core/complex.cpp
  src/core/dual_graph.cpp
  src/core/certificate.cpp
  src/core/filtration.cpp
  src/core/persistence.cpp
  src/core/witness.cpp
  src/core/sums.cpp
  src/core/rings.cpp)
target_link_libraries(_core PRIVATE CGAL::CGAL Threads::Threads)
if(TBB_FOUND)
  target_link_libraries(_core PRIVATE TBB::tbb TBB::tbbmalloc)
  target_compile_definitions(_core PRIVATE CGAL_LINKED_WITH_TBB EBCAGE_HAVE_TBB)
endif()
target_compile_options(_core PRIVATE -O2 -Wall)
install(TARGETS _core LIBRARY DESTINATION ebcage)
