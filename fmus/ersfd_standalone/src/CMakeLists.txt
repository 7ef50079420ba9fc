# Rebuild the binary of ErsfdDamperStandalone.fmu (FMI 2.0) or ErsfdDamperStandalone3.fmu (FMI 3.0) for
# this platform, from the sources/ folder of the unzipped FMU (it holds this file, the C sources, the
# generated gcs_config.h and the FMI headers):
#
#   cmake -S <unzipped>/sources -B build -DCMAKE_BUILD_TYPE=Release
#   cmake --build build --config Release --target install
#
# installs the library into <unzipped>/binaries/<platform>/; zip the folder again (modelDescription.xml at
# the top). The FMI version follows from the interface sources present (gcs_fmi2.c or gcs_fmi3.c), the model
# identifier from gcs_config.h. docs/standalone_fmu.md has the details.
cmake_minimum_required(VERSION 3.15)

file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/gcs_config.h" _id REGEX "#define GCS_MODEL_IDENTIFIER ")
string(REGEX REPLACE ".*\"(.*)\".*" "\\1" MODEL_IDENTIFIER "${_id}")
if(NOT MODEL_IDENTIFIER)
  message(FATAL_ERROR "gcs_config.h does not define GCS_MODEL_IDENTIFIER (use the sources/ of a built FMU)")
endif()

project(${MODEL_IDENTIFIER} C)
set(CMAKE_C_STANDARD 99)

if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/gcs_fmi3.c")
  set(FMI_VERSION 3)
  set(INTERFACE_SOURCES gcs_fmi3.c gcs_fmi3_unsupported.c)
else()
  set(FMI_VERSION 2)
  set(INTERFACE_SOURCES gcs_fmi2.c)
endif()

add_library(${MODEL_IDENTIFIER} SHARED
  gcs_ersfd_surrogate.c gcs_ersfd_hmin.c gcs_ersfd_damper.c gcs_ersfd_library.c gcs_ersfd_ring.c
  gcs_ersfd_ring_dynamics.c gcs_ersfd_ring_rate.c gcs_ersfd_ring_library.c gcs_ersfd_resource.c
  gcs_ersfd_common.c gcs_fmi_core.c ${INTERFACE_SOURCES})
target_include_directories(${MODEL_IDENTIFIER} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
set_target_properties(${MODEL_IDENTIFIER} PROPERTIES PREFIX "" C_VISIBILITY_PRESET hidden)
if(NOT MSVC)
  target_link_libraries(${MODEL_IDENTIFIER} PRIVATE m)
endif()
if(MSVC)
  target_compile_definitions(${MODEL_IDENTIFIER} PRIVATE _CRT_SECURE_NO_WARNINGS)
  set_property(TARGET ${MODEL_IDENTIFIER} PROPERTY MSVC_RUNTIME_LIBRARY "MultiThreaded")
endif()

# The platform folder of the FMI standard: linux64 / win64 / darwin64 (FMI 2.0),
# <arch>-linux / <arch>-windows / <arch>-darwin (FMI 3.0).
string(TOLOWER "${CMAKE_SYSTEM_PROCESSOR}" _arch)
if(_arch MATCHES "amd64|x86_64")
  set(_arch x86_64)
elseif(_arch MATCHES "arm64|aarch64")
  set(_arch aarch64)
endif()
if(WIN32)
  set(_os windows)
  set(_fmi2 win64)
elseif(APPLE)
  set(_os darwin)
  set(_fmi2 darwin64)
else()
  set(_os linux)
  set(_fmi2 linux64)
endif()
if(FMI_VERSION EQUAL 3)
  set(PLATFORM_DIR "${_arch}-${_os}")
else()
  set(PLATFORM_DIR "${_fmi2}")
endif()
set(FMU_BINARIES_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../binaries/${PLATFORM_DIR}" CACHE PATH
    "where the install target puts the library")
install(TARGETS ${MODEL_IDENTIFIER} LIBRARY DESTINATION "${FMU_BINARIES_DIR}" RUNTIME DESTINATION "${FMU_BINARIES_DIR}")
