# The compiled kernel noc._kernel, built by scikit-build-core (pyproject.toml) against the
# Pinocchio, eigenpy and Boost.Python of the `pin` wheel (its cmeel prefix), never a copy.
cmake_minimum_required(VERSION 3.22)
project(noc_kernel LANGUAGES CXX)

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
