cmake_minimum_required(VERSION 3.16)
project(pose_aware_depth CXX)

# Release by default: an empty CMAKE_BUILD_TYPE builds without optimisation. Portable flags only:
# no -march=native (binaries must run on any x86-64) and no -ffast-math (it breaks std::isnan and
# with it the NaN-for-invalid policy).
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(PADEPTH_BUILD_BENCHMARKS "Build the Google Benchmark executables in bench/" ON)
# All three layers by default, so that catkin_make / catkin build / a Debian package build give the
# whole package; -DPADEPTH_WITH_ROS=OFF (and -DPADEPTH_WITH_TORCH=OFF) build the lower layers alone.
option(PADEPTH_WITH_TORCH "Build the LibTorch layer (predictor, trainer) and its padepth verbs" ON)
option(PADEPTH_WITH_ROS "Build the ROS layer (nodelet, rosbag tools, messages); needs PADEPTH_WITH_TORCH" ON)
if(PADEPTH_WITH_ROS AND NOT PADEPTH_WITH_TORCH)
  message(FATAL_ERROR "PADEPTH_WITH_ROS=ON needs PADEPTH_WITH_TORCH=ON (the nodelet runs the predictor)")
endif()

# Sanitizers for every target of this build, tests included: -DPADEPTH_SANITIZE="address;undefined"
# (scripts/run_tests.sh --sanitize, its own build folder) or "thread" (--sanitize=thread). Findings are
# fatal (-fno-sanitize-recover), so a test that triggers one fails.
set(PADEPTH_SANITIZE "" CACHE STRING "Sanitizers for every target, e.g. address;undefined or thread (empty: none)")
option(PADEPTH_SANITIZE_TORCH_LAYER "With PADEPTH_SANITIZE: instrument the LibTorch layer's library too" ON)
# libFuzzer targets in fuzz/ (clang++ only; scripts/fuzz.sh builds them in their own folder).
option(PADEPTH_BUILD_FUZZERS "Build the libFuzzer targets in fuzz/ (needs clang++)" OFF)
if(PADEPTH_SANITIZE)
  string(REPLACE ";" "," PADEPTH_SANITIZE_FLAGS "${PADEPTH_SANITIZE}")
  add_compile_options(-fsanitize=${PADEPTH_SANITIZE_FLAGS} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${PADEPTH_SANITIZE_FLAGS})
endif()
if(PADEPTH_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "PADEPTH_BUILD_FUZZERS needs clang++ (-DCMAKE_CXX_COMPILER=clang++): libFuzzer is clang's")
  endif()
  # Coverage feedback from the libraries' readers, not only from the fuzz targets' own files.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

set(PADEPTH_CATKIN_COMPONENTS)
if(PADEPTH_WITH_ROS)
  set(PADEPTH_CATKIN_COMPONENTS roscpp nodelet pluginlib image_transport cv_bridge sensor_msgs std_msgs
    geometry_msgs diagnostic_updater diagnostic_msgs tf2 tf2_ros tf2_eigen tf2_msgs tf2_geometry_msgs
    rosbag roslib message_generation dynamic_reconfigure message_filters)
endif()
find_package(catkin REQUIRED COMPONENTS ${PADEPTH_CATKIN_COMPONENTS})
if(PADEPTH_WITH_ROS)
  add_message_files(DIRECTORY msg FILES PosePrior.msg PoseCheck.msg)
  generate_messages(DEPENDENCIES std_msgs)
  # The nodelet's runtime-tunable parameters (docs/NODES.md): pose_aware_depth/DepthNodeletConfig.h.
  generate_dynamic_reconfigure_options(cfg/DepthNodelet.cfg)
endif()
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(Threads REQUIRED)

# One catkin_package() for every layer set; its CATKIN_DEPENDS are the packages whose headers the
# public ROS headers include (catkin_lint checks them against the find_package components).
set(PADEPTH_EXPORTED_LIBRARIES pose_aware_depth_core)
set(PADEPTH_CATKIN_DEPENDS)
if(PADEPTH_WITH_TORCH)
  list(APPEND PADEPTH_EXPORTED_LIBRARIES pose_aware_depth_inference)
endif()
if(PADEPTH_WITH_ROS)
  list(APPEND PADEPTH_EXPORTED_LIBRARIES pose_aware_depth_ros)
  set(PADEPTH_CATKIN_DEPENDS ${PADEPTH_CATKIN_COMPONENTS})
  list(REMOVE_ITEM PADEPTH_CATKIN_DEPENDS message_generation)
  list(APPEND PADEPTH_CATKIN_DEPENDS message_runtime)
endif()
catkin_package(
  INCLUDE_DIRS include
  LIBRARIES ${PADEPTH_EXPORTED_LIBRARIES}
  CATKIN_DEPENDS ${PADEPTH_CATKIN_DEPENDS}
  DEPENDS OpenCV)

set(PADEPTH_WARNINGS -Wall -Wextra -Wno-unused-parameter)

# ---------------------------------------------------------------------------------------------------
# Layer 1: core. ROS-free and Torch-free: Eigen, OpenCV and the standard library only.
# ---------------------------------------------------------------------------------------------------
# One folder per core module (src/core/<module>/, include/pose_aware_depth/core/<module>/; docs/ARCHITECTURE.md):
# the folders are for people, the layer stays one library.
file(GLOB_RECURSE PADEPTH_CORE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/core/*.cpp)
# Furnished rooms (src/core/furniture/, docs/FURNISHED_ROOMS.md): Sweet Home 3D catalogues read with
# libzip + Assimp and ray traced with Embree 3 (amd64 only). Optional: without those libraries only
# furniture_unavailable.cpp is built, whose entry points say which Debian packages to install, and
# everything else builds and behaves as before.
option(PADEPTH_WITH_FURNITURE "Build the furnished-room generator when Embree 3, Assimp and libzip are found" ON)
set(PADEPTH_FURNITURE_FOUND OFF)
if(PADEPTH_WITH_FURNITURE AND CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  find_package(embree 3 QUIET)
  find_package(assimp QUIET)
  # libzip by hand: Debian's libzip-config.cmake fails when the zip tools (zipcmp, ...) are absent.
  find_path(PADEPTH_LIBZIP_INCLUDE_DIR zip.h)
  find_library(PADEPTH_LIBZIP_LIBRARY zip)
  if(embree_FOUND AND assimp_FOUND AND PADEPTH_LIBZIP_INCLUDE_DIR AND PADEPTH_LIBZIP_LIBRARY)
    set(PADEPTH_FURNITURE_FOUND ON)
  endif()
endif()
file(GLOB PADEPTH_FURNITURE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/core/furniture/*.cpp)
list(REMOVE_ITEM PADEPTH_CORE_SOURCES ${PADEPTH_FURNITURE_SOURCES})
set(PADEPTH_FURNITURE_STUB ${PROJECT_SOURCE_DIR}/src/core/furniture/furniture_unavailable.cpp)
# Built either way: the --scenes words and the rooms' parameters.
list(APPEND PADEPTH_CORE_SOURCES ${PROJECT_SOURCE_DIR}/src/core/furniture/furniture_params.cpp)
list(REMOVE_ITEM PADEPTH_FURNITURE_SOURCES ${PROJECT_SOURCE_DIR}/src/core/furniture/furniture_params.cpp)
if(PADEPTH_FURNITURE_FOUND)
  list(REMOVE_ITEM PADEPTH_FURNITURE_SOURCES ${PADEPTH_FURNITURE_STUB})
  list(APPEND PADEPTH_CORE_SOURCES ${PADEPTH_FURNITURE_SOURCES})
  message(STATUS "pose_aware_depth: furnished rooms on (Embree ${embree_VERSION}, Assimp ${assimp_VERSION}, libzip)")
else()
  list(APPEND PADEPTH_CORE_SOURCES ${PADEPTH_FURNITURE_STUB})
  message(STATUS "pose_aware_depth: furnished rooms off (needs libembree-dev, libassimp-dev, libzip-dev on amd64)")
endif()
add_library(pose_aware_depth_core ${PADEPTH_CORE_SOURCES})
target_include_directories(pose_aware_depth_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(pose_aware_depth_core PUBLIC Eigen3::Eigen ${OpenCV_LIBS} Threads::Threads)
target_compile_options(pose_aware_depth_core PRIVATE ${PADEPTH_WARNINGS})
target_compile_definitions(pose_aware_depth_core PUBLIC
  PADEPTH_VERSION="${pose_aware_depth_VERSION}")
if(PADEPTH_FURNITURE_FOUND)
  # Private: no public header of ours includes Embree, Assimp or libzip.
  target_link_libraries(pose_aware_depth_core PRIVATE embree assimp::assimp ${PADEPTH_LIBZIP_LIBRARY})
  target_include_directories(pose_aware_depth_core SYSTEM PRIVATE ${PADEPTH_LIBZIP_INCLUDE_DIR})
endif()

# ---------------------------------------------------------------------------------------------------
# Layer 2: inference and training (LibTorch). Torch headers stay inside src/inference: the public
# headers in include/pose_aware_depth/inference/ never include them, so users and the ROS layer
# compile without Torch's headers (each Torch translation unit costs ~10 s and ~1 GB to compile).
# ---------------------------------------------------------------------------------------------------
if(PADEPTH_WITH_TORCH)
  find_package(Torch REQUIRED)
  find_package(nlohmann_json REQUIRED)
  file(GLOB PADEPTH_INFERENCE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/inference/*.cpp)
  add_library(pose_aware_depth_inference ${PADEPTH_INFERENCE_SOURCES})
  target_link_libraries(pose_aware_depth_inference
    PUBLIC pose_aware_depth_core nlohmann_json::nlohmann_json
    PRIVATE ${TORCH_LIBRARIES})
  target_compile_options(pose_aware_depth_inference PRIVATE ${PADEPTH_WARNINGS})
  # Data-parallel training (c10d, src/inference/distributed.cpp): ProcessGroupGloo is declared only
  # with USE_C10D_GLOO and lives in libgloo (libgloo-dev); NCCL only with a CUDA LibTorch
  # (-DTorch_DIR=<libtorch>/share/cmake/Torch).
  find_library(PADEPTH_GLOO_LIBRARY gloo)
  target_compile_definitions(pose_aware_depth_inference PRIVATE USE_C10D_GLOO)
  if(PADEPTH_GLOO_LIBRARY)
    target_link_libraries(pose_aware_depth_inference PRIVATE ${PADEPTH_GLOO_LIBRARY})
  endif()
  if(TORCH_CUDA_LIBRARIES)
    target_compile_definitions(pose_aware_depth_inference PRIVATE USE_C10D_NCCL PADEPTH_WITH_NCCL)
  endif()
  # Only the trainer looks up scripts/make_models.py in the source tree; the define stays on its one
  # file so the other translation units do not depend on where the source lies (ccache hits across
  # checkouts).
  set_property(SOURCE ${PROJECT_SOURCE_DIR}/src/inference/trainer_model_init.cpp APPEND PROPERTY
    COMPILE_DEFINITIONS PADEPTH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # A sanitizer build may leave this layer uninstrumented (-DPADEPTH_SANITIZE_TORCH_LAYER=OFF, what
  # run_tests.sh --sanitize does without --with-torch-tests): its Torch translation units are the
  # build's slowest by far, and the core and ROS tests that link it still run with the sanitizers on
  # their own code (LibTorch itself is never instrumented).
  if(PADEPTH_SANITIZE AND NOT PADEPTH_SANITIZE_TORCH_LAYER)
    get_target_property(_padepth_inference_options pose_aware_depth_inference COMPILE_OPTIONS)
    list(REMOVE_ITEM _padepth_inference_options
      -fsanitize=${PADEPTH_SANITIZE_FLAGS} -fno-sanitize-recover=all)
    set_target_properties(pose_aware_depth_inference PROPERTIES COMPILE_OPTIONS "${_padepth_inference_options}")
  endif()
  install(TARGETS pose_aware_depth_inference
    ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
    LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
  # `padepth train --arch` runs it; an installed trainer looks for it in share/<package>/scripts. It
  # imports model_source_paths.py from its own folder.
  install(PROGRAMS scripts/make_models.py scripts/model_source_paths.py
          DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}/scripts)
endif()

# ---------------------------------------------------------------------------------------------------
# Layer 3: ROS (nodelet, pose sources on tf/IMU messages, rosbag reading and writing).
# ---------------------------------------------------------------------------------------------------
if(PADEPTH_WITH_ROS)
  file(GLOB PADEPTH_ROS_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/ros/*.cpp)
  add_library(pose_aware_depth_ros ${PADEPTH_ROS_SOURCES})
  include_directories(SYSTEM ${catkin_INCLUDE_DIRS})
  target_link_libraries(pose_aware_depth_ros PUBLIC pose_aware_depth_inference ${catkin_LIBRARIES})
  add_dependencies(pose_aware_depth_ros ${PROJECT_NAME}_generate_messages_cpp ${PROJECT_NAME}_gencfg
    ${catkin_EXPORTED_TARGETS})
  target_compile_options(pose_aware_depth_ros PRIVATE ${PADEPTH_WARNINGS})
  # The nodelet plugin library (nodelet_plugins.xml names it as lib/libpose_aware_depth_ros).
  install(TARGETS pose_aware_depth_ros
    ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
    LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
  # The replay evaluator node of launch/replay_eval.launch (its class is in src/ros/, issue 6).
  add_executable(replay_evaluator src/ros_nodes/replay_evaluator.cpp)
  target_link_libraries(replay_evaluator pose_aware_depth_ros)
  target_compile_options(replay_evaluator PRIVATE ${PADEPTH_WARNINGS})
  set_target_properties(replay_evaluator PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/lib/${PROJECT_NAME})
  install(TARGETS replay_evaluator RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
  # A live generated camera + IMU + tf (launch/synthetic_camera.launch; the soak of docs/PERFORMANCE.md).
  add_executable(synthetic_camera src/ros_nodes/synthetic_camera.cpp)
  target_link_libraries(synthetic_camera pose_aware_depth_ros)
  target_compile_options(synthetic_camera PRIVATE ${PADEPTH_WARNINGS})
  set_target_properties(synthetic_camera PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/lib/${PROJECT_NAME})
  install(TARGETS synthetic_camera RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
  install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
  install(DIRECTORY launch config models DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
endif()

# ---------------------------------------------------------------------------------------------------
# The padepth command line: one executable, one file per verb (src/tools/cmd_*.cpp).
# ---------------------------------------------------------------------------------------------------
file(GLOB PADEPTH_TOOL_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/tools/*.cpp)
if(PADEPTH_WITH_TORCH)
  file(GLOB PADEPTH_TORCH_TOOL_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/tools/inference/*.cpp)
  list(APPEND PADEPTH_TOOL_SOURCES ${PADEPTH_TORCH_TOOL_SOURCES})
endif()
if(PADEPTH_WITH_ROS)
  file(GLOB PADEPTH_ROS_TOOL_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/tools/ros/*.cpp)
  list(APPEND PADEPTH_TOOL_SOURCES ${PADEPTH_ROS_TOOL_SOURCES})
endif()
add_executable(padepth ${PADEPTH_TOOL_SOURCES})
target_include_directories(padepth PRIVATE ${PROJECT_SOURCE_DIR}/src/tools)
target_link_libraries(padepth PRIVATE pose_aware_depth_core)
if(PADEPTH_WITH_TORCH)
  target_link_libraries(padepth PRIVATE pose_aware_depth_inference)
endif()
if(PADEPTH_WITH_ROS)
  target_link_libraries(padepth PRIVATE pose_aware_depth_ros)
endif()
target_compile_options(padepth PRIVATE ${PADEPTH_WARNINGS})
# Also place padepth in the build folder's bin/ so users and scripts find it without rosrun.
set_target_properties(padepth PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/lib/${PROJECT_NAME})

# ---------------------------------------------------------------------------------------------------
# Tests. test/core/ links only the core.
# ---------------------------------------------------------------------------------------------------
if(CATKIN_ENABLE_TESTING)
  file(GLOB_RECURSE PADEPTH_CORE_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/core/*.cpp)
  if(NOT PADEPTH_FURNITURE_FOUND)
    # Without the furniture libraries only the --scenes test runs (its message names the packages).
    file(GLOB PADEPTH_FURNITURE_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/core/furniture/*.cpp)
    list(REMOVE_ITEM PADEPTH_FURNITURE_TESTS ${PROJECT_SOURCE_DIR}/test/core/furniture/test_scenes_flag.cpp)
    list(REMOVE_ITEM PADEPTH_CORE_TESTS ${PADEPTH_FURNITURE_TESTS})
  endif()
  catkin_add_gtest(test_core ${PADEPTH_CORE_TESTS})
  target_link_libraries(test_core pose_aware_depth_core)
  if(PADEPTH_FURNITURE_FOUND)
    # The catalogue tests write their zip fixtures with libzip.
    target_link_libraries(test_core ${PADEPTH_LIBZIP_LIBRARY})
    target_include_directories(test_core SYSTEM PRIVATE ${PADEPTH_LIBZIP_INCLUDE_DIR})
  endif()
  target_compile_definitions(test_core PRIVATE
    PADEPTH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    PADEPTH_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/test/data"
    PADEPTH_EXE="${CATKIN_DEVEL_PREFIX}/lib/${PROJECT_NAME}/padepth")
  add_dependencies(test_core padepth)

  if(PADEPTH_WITH_TORCH)
    file(GLOB PADEPTH_INFERENCE_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/inference/*.cpp)
    catkin_add_gtest(test_inference ${PADEPTH_INFERENCE_TESTS})
    target_link_libraries(test_inference pose_aware_depth_inference)
    target_compile_definitions(test_inference PRIVATE
      PADEPTH_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/test/data"
      PADEPTH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      PADEPTH_EXE="${CATKIN_DEVEL_PREFIX}/lib/${PROJECT_NAME}/padepth")
    if(PADEPTH_FURNITURE_FOUND)
      # The shipped quality model's furnished-room test renders with the furniture generator.
      target_compile_definitions(test_inference PRIVATE PADEPTH_FURNITURE_FOUND)
    endif()
    add_dependencies(test_inference padepth)
  endif()

  if(PADEPTH_WITH_ROS)
    # The install space (catkin_make install, catkin build --install): installs this build into a
    # scratch prefix and checks that what a user's roslaunch and padepth need is there and loads.
    catkin_add_gtest(test_install test/install/test_install.cpp)
    target_compile_definitions(test_install PRIVATE PADEPTH_BUILD_DIR="${CMAKE_BINARY_DIR}")
    add_dependencies(test_install padepth pose_aware_depth_ros replay_evaluator synthetic_camera)
    # The package as rosrun / rospack / pluginlib see it, and catkin_lint (run in the catkin
    # workspace that scripts/run_tests.sh builds).
    catkin_add_gtest(test_catkin_package test/install/test_catkin_package.cpp)
    target_compile_definitions(test_catkin_package PRIVATE PADEPTH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      PADEPTH_DEVEL_DIR="${CATKIN_DEVEL_PREFIX}")
    add_dependencies(test_catkin_package padepth pose_aware_depth_ros replay_evaluator synthetic_camera)

    find_package(rostest REQUIRED)
    # Small untrained TorchScript models for the ROS tests, made at build time by one python run
    # (scripts/make_models.py underneath); the rostests get their folder as the launch argument
    # test_models, the unit tests as PADEPTH_TEST_MODEL_DIR.
    set(PADEPTH_ROS_TEST_MODELS ${CMAKE_BINARY_DIR}/test_models)
    add_custom_command(OUTPUT ${PADEPTH_ROS_TEST_MODELS}/stamp
      COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/ros/make_test_models.py ${PADEPTH_ROS_TEST_MODELS}
      DEPENDS ${PROJECT_SOURCE_DIR}/test/ros/make_test_models.py ${PROJECT_SOURCE_DIR}/scripts/make_models.py
              ${PROJECT_SOURCE_DIR}/models/default_cpp_pda.pt
      COMMENT "Making the ROS tests' TorchScript models in ${PADEPTH_ROS_TEST_MODELS}")
    add_custom_target(padepth_ros_test_models DEPENDS ${PADEPTH_ROS_TEST_MODELS}/stamp)
    # gtest-only ROS-layer tests (no roscore): test/ros/unit/*.cpp -> test_ros_unit.
    file(GLOB PADEPTH_ROS_UNIT_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/ros/unit/*.cpp)
    if(NOT PADEPTH_FURNITURE_FOUND)
      list(REMOVE_ITEM PADEPTH_ROS_UNIT_TESTS ${PROJECT_SOURCE_DIR}/test/ros/unit/test_furnished_sequence.cpp)
    endif()
    if(PADEPTH_ROS_UNIT_TESTS)
      catkin_add_gtest(test_ros_unit ${PADEPTH_ROS_UNIT_TESTS})
      target_link_libraries(test_ros_unit pose_aware_depth_ros)
      if(PADEPTH_FURNITURE_FOUND)
        # The furnished sequence's catalogue fixture is written with libzip.
        target_link_libraries(test_ros_unit ${PADEPTH_LIBZIP_LIBRARY})
        target_include_directories(test_ros_unit SYSTEM PRIVATE ${PADEPTH_LIBZIP_INCLUDE_DIR})
      endif()
      target_include_directories(test_ros_unit PRIVATE ${PROJECT_SOURCE_DIR}/test/ros)
      target_compile_definitions(test_ros_unit PRIVATE PADEPTH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
        PADEPTH_TEST_MODEL_DIR="${PADEPTH_ROS_TEST_MODELS}"
        PADEPTH_EXE="${CATKIN_DEVEL_PREFIX}/lib/${PROJECT_NAME}/padepth")
      add_dependencies(test_ros_unit padepth padepth_ros_test_models)
    endif()
    # rostests: each test/ros/<name>.test runs the gtest node test/ros/<name>.cpp (rostest starts
    # its own roscore). Like add_rostest_gtest, plus the models and the test_models argument.
    file(GLOB PADEPTH_ROSTESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/ros/*.test)
    foreach(t ${PADEPTH_ROSTESTS})
      get_filename_component(name ${t} NAME_WE)
      if(EXISTS ${PROJECT_SOURCE_DIR}/test/ros/${name}.cpp AND GTEST_FOUND)
        add_executable(${name} EXCLUDE_FROM_ALL test/ros/${name}.cpp)
        target_include_directories(${name} PRIVATE ${GTEST_INCLUDE_DIRS} ${PROJECT_SOURCE_DIR}/test/ros)
        target_link_libraries(${name} ${GTEST_LIBRARIES} pose_aware_depth_ros ${catkin_LIBRARIES})
        target_compile_definitions(${name} PRIVATE PADEPTH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
          PADEPTH_TEST_MODEL_DIR="${PADEPTH_ROS_TEST_MODELS}"
          PADEPTH_EXE="${CATKIN_DEVEL_PREFIX}/lib/${PROJECT_NAME}/padepth")
        add_dependencies(${name} padepth padepth_ros_test_models)
        if(TARGET tests)
          add_dependencies(tests ${name} padepth_ros_test_models)
        endif()
        add_rostest(test/ros/${name}.test DEPENDENCIES ${name} padepth_ros_test_models
          ARGS test_models:=${PADEPTH_ROS_TEST_MODELS})
      else()
        add_rostest(test/ros/${name}.test ARGS test_models:=${PADEPTH_ROS_TEST_MODELS})
      endif()
    endforeach()
  endif()
endif()

# ThreadSanitizer (PADEPTH_SANITIZE=thread, scripts/run_tests.sh --sanitize=thread): the worker hand-off
# tests, Torch-free (Debian's LibTorch and its OpenMP are not instrumented: TSan would report their
# internals). test/threads/ holds the worker-shaped tests with a stand-in predictor.
if(CATKIN_ENABLE_TESTING AND PADEPTH_SANITIZE MATCHES "thread")
  file(GLOB PADEPTH_THREAD_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/threads/*.cpp)
  catkin_add_gtest(test_threads ${PADEPTH_THREAD_TESTS} test/ros/unit/test_latest_slot.cpp)
  target_include_directories(test_threads PRIVATE ${PROJECT_SOURCE_DIR}/include)
  target_link_libraries(test_threads Threads::Threads)
endif()

# libFuzzer targets: one per reader (fuzz/fuzz_<reader>.cpp), seed corpora in fuzz/corpus/<reader>/.
# They link one static library of the readers and what those need: the core's file readers and the
# Torch-free readers of the upper layers (contract, YAML, message conversions). A fuzz build compiles
# about 20 files and no Torch translation unit.
if(PADEPTH_BUILD_FUZZERS)
  set(PADEPTH_FUZZ_READERS)
  foreach(f base/printable base/input_limits base/staged_file base/output_path data/array_io data/dataset_io geometry/rgbd_sample
      geometry/camera_model geometry/camera_pose synth/pose_pool_io synth/pose_presets geometry/pose_encoding
      geometry/imu_gravity_estimator outputs/depth_output outputs/depth_normalisation geometry/model_input
      geometry/cpp_encoder synth/scene_generator synth/scene_furniture synth/scene_realism synth/scene_geometry
      synth/scene_materials)
    list(APPEND PADEPTH_FUZZ_READERS src/core/${f}.cpp)
  endforeach()
  if(PADEPTH_WITH_TORCH)
    list(APPEND PADEPTH_FUZZ_READERS src/inference/model_contract.cpp)
  endif()
  if(PADEPTH_WITH_ROS)
    list(APPEND PADEPTH_FUZZ_READERS src/ros/conversions.cpp src/ros/yaml_config.cpp src/ros/pipeline_names.cpp)
  endif()
  add_library(padepth_fuzz_readers STATIC EXCLUDE_FROM_ALL ${PADEPTH_FUZZ_READERS})
  # The ROS include folders come from the directory-wide include_directories of the ROS layer.
  target_include_directories(padepth_fuzz_readers PUBLIC ${PROJECT_SOURCE_DIR}/include)
  target_compile_definitions(padepth_fuzz_readers PUBLIC PADEPTH_VERSION="${pose_aware_depth_VERSION}")
  target_link_libraries(padepth_fuzz_readers PUBLIC Eigen3::Eigen ${OpenCV_LIBS} Threads::Threads ${catkin_LIBRARIES})
  if(PADEPTH_WITH_TORCH)
    target_link_libraries(padepth_fuzz_readers PUBLIC nlohmann_json::nlohmann_json)
  endif()
  if(PADEPTH_WITH_ROS)
    add_dependencies(padepth_fuzz_readers ${PROJECT_NAME}_generate_messages_cpp)
  endif()
  file(GLOB PADEPTH_FUZZERS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/fuzz/fuzz_*.cpp)
  add_custom_target(padepth_fuzzers)
  foreach(src ${PADEPTH_FUZZERS})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} EXCLUDE_FROM_ALL ${src})
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(${name} padepth_fuzz_readers)
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
    add_dependencies(padepth_fuzzers ${name})
  endforeach()
endif()

# ---------------------------------------------------------------------------------------------------
# Benchmarks (not run by the tests; figures go to docs/PERFORMANCE.md).
# ---------------------------------------------------------------------------------------------------
if(PADEPTH_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  file(GLOB PADEPTH_BENCHES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bench/bench_*.cpp)
  if(NOT PADEPTH_FURNITURE_FOUND)
    list(REMOVE_ITEM PADEPTH_BENCHES ${PROJECT_SOURCE_DIR}/bench/bench_furnished_render.cpp)
  endif()
  foreach(src ${PADEPTH_BENCHES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} pose_aware_depth_core benchmark::benchmark)
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
  endforeach()
endif()

install(TARGETS pose_aware_depth_core padepth
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
