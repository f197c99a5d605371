# tests: every tests/unit/test_*.c is a CTest test linked with libhaze; every
# tests/cli/*.sh is a CTest test run with the haze binary, source and build folders.
# A test that cannot run here (the MPI tests without MPI) exits with HZ_SKIP_CODE, which
# CTest reports as skipped, never as passed.
set(HZ_SKIP_CODE 77)
file(GLOB UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_*.c)
foreach(src ${UNIT_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src} ${CMAKE_CURRENT_SOURCE_DIR}/unit/testlib.c)
  target_link_libraries(${name} PRIVATE haze)
  target_include_directories(${name} PRIVATE ${HAZE_PRIVATE_INCLUDES}) # tests reach internals
  target_compile_definitions(${name} PRIVATE _POSIX_C_SOURCE=200809L
    HZ_SOURCE_DIR="${CMAKE_SOURCE_DIR}" HZ_BUILD_DIR="${CMAKE_BINARY_DIR}")
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE ${HZ_SKIP_CODE})
endforeach()

file(GLOB CLI_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.sh)
foreach(script ${CLI_TESTS})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME cli_${name} COMMAND bash ${script} $<TARGET_FILE:haze_cli> ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
  set_tests_properties(cli_${name} PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE ${HZ_SKIP_CODE})
endforeach()

# Python tests (tests/python/test_*.py, the haze module over the shared libhaze, with the
# system python3) and Blender tests (tests/blender/test_*.py, the add-on in a headless
# Blender): each skips (HZ_SKIP_CODE) where its python3 or blender is absent.
file(GLOB PY_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py)
foreach(script ${PY_TESTS})
  get_filename_component(name ${script} NAME_WE)
  string(REGEX REPLACE "^test_" "" name ${name})
  add_test(NAME python_${name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/python/run.sh ${script}
           $<TARGET_FILE:haze_cli> $<TARGET_FILE:haze_shared> ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
  set_tests_properties(python_${name} PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE ${HZ_SKIP_CODE})
endforeach()
file(GLOB BLENDER_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/blender/test_*.py)
foreach(script ${BLENDER_TESTS})
  get_filename_component(name ${script} NAME_WE)
  string(REGEX REPLACE "^test_" "" name ${name})
  add_test(NAME blender_${name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/blender/run.sh ${script}
           $<TARGET_FILE:haze_cli> $<TARGET_FILE:haze_shared> ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
  set_tests_properties(blender_${name} PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE ${HZ_SKIP_CODE})
endforeach()

# The layers (src/README.md): every include under src/ and tools/ points to its own layer or a
# lower one (layer_check); layer_check_fails runs the same script on fixture trees that each
# plant one fault (tests/layers) and requires it to find each.
add_test(NAME layer_check COMMAND python3 ${CMAKE_SOURCE_DIR}/tools/check_layers.py ${CMAKE_SOURCE_DIR})
add_test(NAME layer_check_fails COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layers/run.sh
         ${CMAKE_SOURCE_DIR}/tools/check_layers.py ${CMAKE_CURRENT_SOURCE_DIR}/layers)

# The public header compiles alone, as C99, C11 and C++17, with every warning an error (Embree's
# model): a build-time check, so a header that needs another include or a newer C fails the
# build. Only include/ is on its include path.
foreach(std 99 11)
  add_library(header_c${std} OBJECT ${CMAKE_CURRENT_SOURCE_DIR}/package/header_alone.c)
  set_target_properties(header_c${std} PROPERTIES C_STANDARD ${std} C_EXTENSIONS OFF)
  target_include_directories(header_c${std} PRIVATE ${CMAKE_SOURCE_DIR}/include)
  target_compile_options(header_c${std} PRIVATE -Werror)
endforeach()
add_library(header_cxx17 OBJECT ${CMAKE_CURRENT_SOURCE_DIR}/package/header_alone.cpp)
target_include_directories(header_cxx17 PRIVATE ${CMAKE_SOURCE_DIR}/include)
target_compile_options(header_cxx17 PRIVATE -Werror)

# fuzz harnesses: corpus replay tests always, libFuzzer binaries with -DHAZE_FUZZ=ON (tests/fuzz).
add_subdirectory(fuzz)
