# bench: one program per benchmark, each linked with libhaze into build/bench/ (what each
# measures and how to run it: the top comment of its source and docs/performance.md).
#   hall_tool       the hall benchmark's helper (accel statistics, image RMSE); bench/run_hall.sh
#   transmittance   residual ratio tracking against plain ratio tracking on shadow rays
#   alpha_noise     alpha-pass noise and cost, delta against ratio tracking
#   fire            equal-time RMSE of volume emission: collision, volume-light NEE, visibility
#   velocity_cache  the velocity-blur bench's cache (smoke1 plus a "vel" grid) and scenes
#   vds             equal-time RMSE of delta, equiangular and virtual-density-segment sampling
#   grid_load       load time and memory of a grid from .vdb against .nvdb files
#   sampling        RMSE and sigma per sample of independent against Sobol samples, and the transmittance estimators
#   octree_costs    the octree cost model's constants (src/accel/octcost.c): evaluation, segment, descent
#   adaptive        RMSE of adaptive sampling (render.noise_target) against uniform, at equal
#                   samples and equal time; bench/run_adaptive.sh runs it on four scenes
foreach(bench hall_tool transmittance alpha_noise fire velocity_cache vds grid_load octree_costs adaptive sampling)
  add_executable(${bench} ${CMAKE_CURRENT_SOURCE_DIR}/${bench}.c)
  target_link_libraries(${bench} PRIVATE haze)
  target_include_directories(${bench} PRIVATE ${HAZE_PRIVATE_INCLUDES}) # benches reach internals
  target_compile_definitions(${bench} PRIVATE _POSIX_C_SOURCE=200809L)
  set_target_properties(${bench} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
endforeach()
