# The dynmodels plugin library: MuJoCo engine plugins for the plants that plain MJCF cannot express.
# Built by scikit-build-core against the headers and libmujoco of the pinned mujoco wheel (mujoco-core
# in the build environment), and installed beside the Python package with the MJCF files.
cmake_minimum_required(VERSION 3.18)
project(dynmodels_plugins LANGUAGES C)

find_package(Python COMPONENTS Interpreter REQUIRED)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c
          "import mujoco, os; print(mujoco.HEADERS_DIR); print(os.path.dirname(mujoco.__file__)); print(mujoco.__version__)"
  OUTPUT_VARIABLE MUJOCO_INFO OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE MUJOCO_FOUND)
if(NOT MUJOCO_FOUND EQUAL 0)
  message(FATAL_ERROR "dynmodels: the build needs the mujoco Python package (mujoco-core) to find its headers")
endif()
string(REPLACE "\n" ";" MUJOCO_INFO "${MUJOCO_INFO}")
list(GET MUJOCO_INFO 0 MUJOCO_HEADERS_DIR)
list(GET MUJOCO_INFO 1 MUJOCO_PACKAGE_DIR)
list(GET MUJOCO_INFO 2 MUJOCO_VERSION)
set(MUJOCO_LIBRARY "${MUJOCO_PACKAGE_DIR}/libmujoco.so.${MUJOCO_VERSION}")
if(NOT EXISTS "${MUJOCO_LIBRARY}")
  message(FATAL_ERROR "dynmodels: ${MUJOCO_LIBRARY} not found (the mujoco wheel ships it there)")
endif()
message(STATUS "dynmodels: mujoco ${MUJOCO_VERSION} headers ${MUJOCO_HEADERS_DIR}, library ${MUJOCO_LIBRARY}")

add_library(dynmodels_plugins SHARED register.c stepper.c governor.c vehicle.c jacobian.c)
# HEADERS_DIR is .../mujoco/include/mujoco; sources include <mujoco/mujoco.h>
get_filename_component(MUJOCO_INCLUDE_DIR "${MUJOCO_HEADERS_DIR}" DIRECTORY)
target_include_directories(dynmodels_plugins PRIVATE "${MUJOCO_INCLUDE_DIR}")
target_link_libraries(dynmodels_plugins PRIVATE "${MUJOCO_LIBRARY}" m)
target_compile_options(dynmodels_plugins PRIVATE -O2 -Wall -Wextra -Werror)
target_compile_definitions(dynmodels_plugins PRIVATE DYNMODELS_MUJOCO_VERSION="${MUJOCO_VERSION}")
# Installed as site-packages/dynmodels/plugins/; libmujoco is in site-packages/mujoco/.
set_target_properties(dynmodels_plugins PROPERTIES C_STANDARD 11 INSTALL_RPATH "$ORIGIN/../../mujoco")

install(TARGETS dynmodels_plugins LIBRARY DESTINATION dynmodels/plugins)
install(DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}/../../mjcf/" DESTINATION dynmodels/mjcf FILES_MATCHING PATTERN "*.xml")
