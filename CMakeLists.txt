# The compiled kernel noc._kernel, built by scikit-build-core (pyproject.toml) against the
# Pinocchio, eigenpy and Boost.Python of the `pin` wheel (its cmeel prefix), never a copy.
# The build is optional: without a usable C++ compiler (or with NOC_BUILD_KERNEL=OFF) the
# pure-Python package installs and noc runs its Python path (one KernelWarning at run time).
cmake_minimum_required(VERSION 3.22)
# no language yet: enabling CXX here would stop the configure step when no compiler is found
project(noc_kernel LANGUAGES NONE)

option(NOC_BUILD_KERNEL "build the compiled kernel noc._kernel (needs a C++17 compiler)" ON)
if(NOT NOC_BUILD_KERNEL)
  message(WARNING "noc._kernel is not built (NOC_BUILD_KERNEL=OFF): the pure-Python package "
                  "installs and noc runs its Python path")
  return()
endif()
# check_language trusts a CMAKE_CXX_COMPILER given on the command line without testing it:
# a path that does not exist is refused here, before enable_language would fail on it
if(DEFINED CMAKE_CXX_COMPILER AND NOT CMAKE_CXX_COMPILER STREQUAL "")
  find_program(NOC_GIVEN_CXX NAMES "${CMAKE_CXX_COMPILER}" NO_CACHE)
  if(NOT NOC_GIVEN_CXX)
    message(WARNING "noc._kernel is not built: the C++ compiler CMAKE_CXX_COMPILER="
                    "${CMAKE_CXX_COMPILER} does not exist; the pure-Python package installs "
                    "and noc runs its Python path (install a C++17 compiler and reinstall to "
                    "build it)")
    return()
  endif()
endif()
include(CheckLanguage)
check_language(CXX)
if(NOT CMAKE_CXX_COMPILER)
  set(NOC_CXX_ENV "")
  if(DEFINED ENV{CXX})
    set(NOC_CXX_ENV " (CXX=$ENV{CXX})")
  endif()
  message(WARNING "noc._kernel is not built: no working C++ compiler was found"
                  "${NOC_CXX_ENV}; the pure-Python package installs and noc runs its Python "
                  "path (install a C++17 compiler, e.g. g++, and reinstall to build it)")
  return()
endif()
enable_language(CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Module NumPy)
# the cmeel prefix of the `pin` wheel in the build environment
execute_process(COMMAND "${Python_EXECUTABLE}" -m cmeel cmake
                OUTPUT_VARIABLE CMEEL_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE
                COMMAND_ERROR_IS_FATAL ANY)
list(APPEND CMAKE_PREFIX_PATH "${CMEEL_PREFIX}")
find_package(pinocchio REQUIRED CONFIG)
find_package(eigenpy REQUIRED CONFIG)

file(GLOB KERNEL_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/cpp/*.cpp")
Python_add_library(_kernel MODULE WITH_SOABI ${KERNEL_SOURCES})
# the defines of pinocchio::pinocchio_headers come with the target; the precompiled
# instantiations of libpinocchio_default with pinocchio_default
target_link_libraries(_kernel PRIVATE pinocchio::pinocchio_default eigenpy::eigenpy)
# installed as noc/_kernel*.so, beside site-packages/cmeel.prefix/lib
set_target_properties(_kernel PROPERTIES
  INSTALL_RPATH "$ORIGIN/../cmeel.prefix/lib"
  BUILD_WITH_INSTALL_RPATH ON)
install(TARGETS _kernel LIBRARY DESTINATION noc)
