# haze: build of libhaze, the haze CLI, tests and benches.
cmake_minimum_required(VERSION 3.18)
# C11 throughout; C++17 for src/fields/openvdb.cpp alone, libopenvdb's C++ behind a C header.
project(haze VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(HAZE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(HAZE_WERROR "Treat warnings as errors" OFF)

add_compile_options(-Wall -Wextra -Wpedantic)
if(HAZE_WERROR)
  add_compile_options(-Werror)
endif()
if(HAZE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
# libFuzzer harnesses (tests/fuzz, docs/fuzzing.md): configure with CC=clang; everything is
# built with coverage instrumentation, AddressSanitizer and UndefinedBehaviorSanitizer.
option(HAZE_FUZZ "Build the libFuzzer harnesses in tests/fuzz (needs clang)" OFF)
if(HAZE_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang" OR NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "HAZE_FUZZ needs clang and clang++ (configure a separate build folder with CC=clang CXX=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
pkg_check_modules(JANSSON REQUIRED IMPORTED_TARGET jansson)
# Only the OpenEXR core C library is used; its headers live in the OpenEXR include folder.
find_path(OPENEXR_CORE_INCLUDE openexr.h PATH_SUFFIXES OpenEXR REQUIRED)
find_library(OPENEXR_CORE_LIB NAMES OpenEXRCore OpenEXRCore-3_1 REQUIRED)
find_path(STB_INCLUDE stb_image_write.h PATH_SUFFIXES stb REQUIRED)
find_library(STB_LIB NAMES stb REQUIRED)
find_library(MATH_LIB m)
pkg_check_modules(ZLIB REQUIRED IMPORTED_TARGET zlib)
pkg_check_modules(LIBPNG REQUIRED IMPORTED_TARGET libpng) # the PNG preview, a row at a time
pkg_check_modules(BLOSC REQUIRED IMPORTED_TARGET blosc)
# Embree 3 ships no pkg-config file on Debian; Assimp does.
find_path(EMBREE3_INCLUDE embree3/rtcore.h REQUIRED)
find_library(EMBREE3_LIB NAMES embree3 REQUIRED)
pkg_check_modules(ASSIMP REQUIRED IMPORTED_TARGET assimp)
# OpenVDB (src/fields/openvdb.cpp): Debian's libopenvdb-dev ships no pkg-config file; its headers
# need Boost's, TBB's and Imath's, and the library logs through log4cplus, which
# openvdb.cpp switches off.
find_path(OPENVDB_INCLUDE openvdb/openvdb.h REQUIRED)
find_path(NANOVDB_BRIDGE_INCLUDE nanovdb/util/OpenToNanoVDB.h REQUIRED)
find_path(BOOST_INCLUDE boost/numeric/conversion/conversion_traits.hpp REQUIRED)
find_library(OPENVDB_LIB NAMES openvdb REQUIRED)
pkg_check_modules(TBB REQUIRED IMPORTED_TARGET tbb)
pkg_check_modules(IMATH REQUIRED IMPORTED_TARGET Imath)
pkg_check_modules(LOG4CPLUS REQUIRED IMPORTED_TARGET log4cplus)

# libhaze: one set of objects, compiled position-independent with hidden visibility, makes
# both the shared library (exporting only the HZ_API functions of include/haze/haze.h) and
# the static one. Only include/ is public: the tests, benches and fuzz harnesses that reach
# internals add HAZE_PRIVATE_INCLUDES to their own targets.
# src/ holds one folder per layer (src/README.md), each its own include directory, so that
# includes stay bare ("name.h") and tools/check_layers.py (CTest layer_check) can tell a
# header's layer by its name.
set(HAZE_LAYERS base fields accel scene render api)
set(HAZE_SOURCES "")
set(HAZE_PRIVATE_INCLUDES "")
foreach(layer ${HAZE_LAYERS})
  file(GLOB layer_sources CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/${layer}/*.c)
  list(APPEND HAZE_SOURCES ${layer_sources})
  list(APPEND HAZE_PRIVATE_INCLUDES ${CMAKE_SOURCE_DIR}/src/${layer})
endforeach()
set(HAZE_DEPS PkgConfig::JANSSON ${OPENEXR_CORE_LIB} ${STB_LIB} Threads::Threads ${MATH_LIB}
    PkgConfig::ZLIB PkgConfig::LIBPNG PkgConfig::BLOSC ${EMBREE3_LIB} PkgConfig::ASSIMP
    ${OPENVDB_LIB} PkgConfig::TBB PkgConfig::IMATH PkgConfig::LOG4CPLUS)
include(GNUInstallDirs)

add_library(haze_objects OBJECT ${HAZE_SOURCES} ${CMAKE_SOURCE_DIR}/src/fields/openvdb.cpp)
# Hidden visibility for the C sources only: openvdb.cpp keeps the default visibility that
# OpenVDB's headers are written for, so that a program linking the static library shares the
# template code of those headers (static members of grid and tree types) with libopenvdb.so.
# The shared library's exports are cut to hz_* by cmake/haze.map whatever a file's visibility
# (openvdb.cpp's only symbols of haze's own are the ovdb_* of its C bridge).
set_target_properties(haze_objects PROPERTIES POSITION_INDEPENDENT_CODE ON C_VISIBILITY_PRESET hidden)
target_include_directories(haze_objects PUBLIC ${CMAKE_SOURCE_DIR}/include
                           PRIVATE ${HAZE_PRIVATE_INCLUDES} ${OPENEXR_CORE_INCLUDE} ${STB_INCLUDE})
target_include_directories(haze_objects SYSTEM PRIVATE ${EMBREE3_INCLUDE})
target_include_directories(haze_objects SYSTEM PRIVATE ${OPENVDB_INCLUDE} ${NANOVDB_BRIDGE_INCLUDE} ${BOOST_INCLUDE})
target_link_libraries(haze_objects PRIVATE ${HAZE_DEPS}) # their include folders
target_compile_definitions(haze_objects PRIVATE $<$<COMPILE_LANGUAGE:C>:_POSIX_C_SOURCE=200809L>)
# openvdb.cpp instantiates OpenVDB's and NanoVDB's templates: with full debug information it
# takes about 3.5 GB of memory to compile under the sanitizers; line tables (-g1), enough for
# their stack traces, take 2.6 GB.
if(HAZE_SANITIZE OR HAZE_FUZZ OR CMAKE_BUILD_TYPE MATCHES "Deb")
  set_source_files_properties(${CMAKE_SOURCE_DIR}/src/fields/openvdb.cpp PROPERTIES COMPILE_OPTIONS -g1)
endif()

add_library(haze_shared SHARED $<TARGET_OBJECTS:haze_objects>)
add_library(haze STATIC $<TARGET_OBJECTS:haze_objects>)
foreach(lib haze_shared haze)
  target_include_directories(${lib} PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include>
                             $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${lib} PRIVATE ${HAZE_DEPS}) # a static library passes them on, link-only
endforeach()
# libhaze holds C++ code (openvdb.cpp): the shared library is linked by the C++ driver, and
# every program that links the static one (the CLI, tests, benches, fuzz harnesses and
# consumers, all C) gets the C++ runtime through its link interface.
set_target_properties(haze_shared PROPERTIES OUTPUT_NAME haze EXPORT_NAME haze VERSION ${PROJECT_VERSION}
                      SOVERSION ${PROJECT_VERSION_MAJOR} LINKER_LANGUAGE CXX)
set_target_properties(haze PROPERTIES OUTPUT_NAME haze EXPORT_NAME haze_static LINKER_LANGUAGE CXX)
# only hz_* leaves the shared library (cmake/haze.map); the CLI test package.sh checks with nm -D
target_link_options(haze_shared PRIVATE -Wl,--version-script=${CMAKE_SOURCE_DIR}/cmake/haze.map)
set_property(TARGET haze_shared APPEND PROPERTY LINK_DEPENDS ${CMAKE_SOURCE_DIR}/cmake/haze.map)
target_link_libraries(haze PRIVATE stdc++)

# the CLI: tools/cli/*.c, on the public API and base's clock.h (one now_seconds)
file(GLOB HAZE_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tools/cli/*.c)
add_executable(haze_cli ${HAZE_CLI_SOURCES})
target_link_libraries(haze_cli PRIVATE haze)
target_include_directories(haze_cli PRIVATE ${CMAKE_SOURCE_DIR}/tools/cli ${CMAKE_SOURCE_DIR}/src/base)
target_compile_definitions(haze_cli PRIVATE _POSIX_C_SOURCE=200809L)
set_target_properties(haze_cli PROPERTIES OUTPUT_NAME haze RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# One frame across many processes: src/render/mpi_render.c holds only stubs unless HAZE_MPI is on.
option(HAZE_MPI "Build haze with MPI, so that mpirun -np N haze render shares a frame among N processes" OFF)
if(HAZE_MPI)
  find_package(MPI REQUIRED COMPONENTS C)
  target_compile_definitions(haze_objects PRIVATE HAZE_MPI=1)
  target_link_libraries(haze_objects PRIVATE MPI::MPI_C)
  target_link_libraries(haze_shared PRIVATE MPI::MPI_C)
  target_link_libraries(haze PRIVATE MPI::MPI_C)
endif()

# ---------------------------------------------------------------- install
# cmake --install BUILD [--prefix DIR]: both libraries, haze.h, the CLI, a pkg-config file
# (haze.pc) and a CMake package (find_package(haze): haze::haze shared, haze::haze_static).
# The static library's private dependencies are in haze.pc's Requires.private/Libs.private
# and found again by hazeConfig.cmake. docs/api.md shows both ways of building against it.
include(CMakePackageConfigHelpers)
install(TARGETS haze_shared haze EXPORT hazeTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS haze_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${CMAKE_SOURCE_DIR}/include/haze/haze.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/haze)
set(HAZE_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/haze)
install(EXPORT hazeTargets NAMESPACE haze:: DESTINATION ${HAZE_CMAKE_DIR})
configure_package_config_file(${CMAKE_SOURCE_DIR}/cmake/hazeConfig.cmake.in ${CMAKE_BINARY_DIR}/hazeConfig.cmake
                              INSTALL_DESTINATION ${HAZE_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_BINARY_DIR}/hazeConfigVersion.cmake VERSION ${PROJECT_VERSION}
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/hazeConfig.cmake ${CMAKE_BINARY_DIR}/hazeConfigVersion.cmake
        DESTINATION ${HAZE_CMAKE_DIR})
# haze.pc: the prefix relative to the file itself, so an install moved with --prefix still works
file(RELATIVE_PATH HAZE_PC_UP "/p/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/p")
string(REGEX REPLACE "/$" "" HAZE_PC_UP "${HAZE_PC_UP}")
set(HAZE_PC_LIBS_PRIVATE "")
foreach(path ${OPENEXR_CORE_LIB} ${EMBREE3_LIB} ${OPENVDB_LIB} ${STB_LIB} ${MATH_LIB} ${MPI_C_LIBRARIES})
  # -lNAME where the linker looks anyway; elsewhere (Open MPI's folder) the file itself
  get_filename_component(dir ${path} DIRECTORY)
  get_filename_component(name ${path} NAME_WE)
  string(REGEX REPLACE "^lib" "" name ${name})
  if(dir IN_LIST CMAKE_C_IMPLICIT_LINK_DIRECTORIES)
    string(APPEND HAZE_PC_LIBS_PRIVATE " -l${name}")
  else()
    string(APPEND HAZE_PC_LIBS_PRIVATE " ${path}")
  endif()
endforeach()
if(HAZE_SANITIZE) # a sanitized libhaze needs the sanitizers' runtime in the program
  string(APPEND HAZE_PC_LIBS_PRIVATE " -fsanitize=address,undefined")
endif()
string(APPEND HAZE_PC_LIBS_PRIVATE " -lstdc++ ${CMAKE_THREAD_LIBS_INIT}") # openvdb.cpp's runtime
set(HAZE_PC_REQUIRES_PRIVATE "jansson zlib libpng blosc assimp tbb Imath log4cplus")
configure_file(${CMAKE_SOURCE_DIR}/cmake/haze.pc.in ${CMAKE_BINARY_DIR}/haze.pc @ONLY)
install(FILES ${CMAKE_BINARY_DIR}/haze.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

enable_testing()
add_subdirectory(tests)
if(EXISTS ${CMAKE_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
