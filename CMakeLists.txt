cmake_minimum_required(VERSION 3.18...3.31)
project(fluidbed LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
option(FLUIDBED_NATIVE "Optimise for the building machine (-march=native)" ON)

find_package(Python 3.11 COMPONENTS Interpreter Development.Module REQUIRED)
execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
                OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT)
find_package(nanobind CONFIG REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
# FFTW3 for the direct pressure solver of lateral-periodic boxes (libfftw3-dev).
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
# MPI for the halo exchange across ranks (Debian: libopenmpi-dev); optional, one process without.
find_package(MPI COMPONENTS CXX)

# The compute core: every .cpp under cpp/ except the bindings.
file(GLOB_RECURSE FLUIDBED_CORE_SOURCES CONFIGURE_DEPENDS cpp/*.cpp)
list(FILTER FLUIDBED_CORE_SOURCES EXCLUDE REGEX "cpp/bindings/")
add_library(fluidbed_core STATIC ${FLUIDBED_CORE_SOURCES})
target_include_directories(fluidbed_core PUBLIC cpp)
target_link_libraries(fluidbed_core PUBLIC OpenMP::OpenMP_CXX PkgConfig::FFTW3)
if(MPI_CXX_FOUND)
  target_link_libraries(fluidbed_core PUBLIC MPI::MPI_CXX)
  target_compile_definitions(fluidbed_core PUBLIC FLUIDBED_WITH_MPI)
endif()
# hypre for the pressure solve across ranks (Debian: libhypre-dev); optional, needs MPI. Its
# pkg-config file where one is installed, else the header and library (Debian ships no .pc).
if(MPI_CXX_FOUND)
  pkg_check_modules(HYPRE QUIET IMPORTED_TARGET HYPRE)
  if(HYPRE_FOUND)
    target_link_libraries(fluidbed_core PUBLIC PkgConfig::HYPRE)
  else()
    find_path(HYPRE_INCLUDE_DIR HYPRE_struct_ls.h PATH_SUFFIXES hypre)
    find_library(HYPRE_LIBRARY HYPRE)
    if(HYPRE_INCLUDE_DIR AND HYPRE_LIBRARY)
      set(HYPRE_FOUND TRUE)
      # SYSTEM: hypre's internal headers (the projection uses two of its vector kernels) warn under -Wextra
      target_include_directories(fluidbed_core SYSTEM PUBLIC ${HYPRE_INCLUDE_DIR})
      target_link_libraries(fluidbed_core PUBLIC ${HYPRE_LIBRARY})
    endif()
  endif()
  if(HYPRE_FOUND)
    target_compile_definitions(fluidbed_core PUBLIC FLUIDBED_WITH_HYPRE)
  endif()
endif()
set_target_properties(fluidbed_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
# -fno-math-errno: sqrt compiles to one instruction (errno is never read)
target_compile_options(fluidbed_core PUBLIC -O3 -fno-math-errno -Wall -Wextra)
if(FLUIDBED_NATIVE)
  target_compile_options(fluidbed_core PUBLIC -march=native)
endif()

file(GLOB FLUIDBED_BINDING_SOURCES CONFIGURE_DEPENDS cpp/bindings/*.cpp)
nanobind_add_module(_core NB_STATIC ${FLUIDBED_BINDING_SOURCES})
target_link_libraries(_core PRIVATE fluidbed_core)
install(TARGETS _core LIBRARY DESTINATION fluidbed)
