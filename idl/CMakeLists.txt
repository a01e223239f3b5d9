# The DDS layer: IDL types, both vendors' bindings generated at build time from rhid.idl, the
# vendor-neutral pub/sub interface (include/rhid/dds) with one backend per vendor, and the
# rhid_dds_probe tool.
#
#   rhid.idl --idlc-----------> rhid.h/.c (Cyclone C types)          } rhid_dds_cyclone
#            --rhid_idl_gen.py-> cyclone_convert.cpp                  }
#            --fastddsgen-----> rhid.h/.cxx, rhidPubSubTypes.*        } rhid_dds_fast
#            --rhid_idl_gen.py-> fast_convert.cpp                     }
#            --rhid_idl_gen.py-> rhid/dds/messages.hpp (neutral structs, everyone)

find_package(CycloneDDS REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(spdlog REQUIRED)
find_package(Python3 REQUIRED COMPONENTS Interpreter)
find_program(RHID_FASTDDSGEN fastddsgen REQUIRED)

set(RHID_IDL ${CMAKE_CURRENT_SOURCE_DIR}/rhid.idl)
set(RHID_IDL_GEN ${CMAKE_CURRENT_SOURCE_DIR}/tools/rhid_idl_gen.py)
set(RHID_DDS_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(RHID_FASTDDS_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/fastdds_gen)

# --- neutral structs and both conversions (one generator run, one source: the IDL)
add_custom_command(
  OUTPUT ${RHID_DDS_GEN_DIR}/include/rhid/dds/messages.hpp
         ${RHID_DDS_GEN_DIR}/cyclone_convert.cpp
         ${RHID_DDS_GEN_DIR}/fast_convert.cpp
  COMMAND Python3::Interpreter ${RHID_IDL_GEN} --idl ${RHID_IDL} --idl-name idl/rhid.idl --out ${RHID_DDS_GEN_DIR}
  DEPENDS ${RHID_IDL} ${RHID_IDL_GEN}
  COMMENT "Generating the neutral DDS messages and conversions from rhid.idl"
  VERBATIM)
add_custom_target(rhid_dds_messages_generate DEPENDS ${RHID_DDS_GEN_DIR}/include/rhid/dds/messages.hpp)

add_library(rhid_dds_messages INTERFACE)
target_include_directories(rhid_dds_messages INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include ${RHID_DDS_GEN_DIR}/include)
add_dependencies(rhid_dds_messages rhid_dds_messages_generate)

# --- Cyclone DDS: idlc, final extensibility pinned (it is idlc's default but announced to change)
idlc_generate(TARGET rhid_idl_cyclone FILES ${RHID_IDL} DEFAULT_EXTENSIBILITY final)

add_library(rhid_dds_cyclone STATIC src/cyclone_participant.cpp ${RHID_DDS_GEN_DIR}/cyclone_convert.cpp)
target_include_directories(rhid_dds_cyclone PRIVATE src)
target_link_libraries(rhid_dds_cyclone PUBLIC rhid_dds_messages PRIVATE rhid_idl_cyclone CycloneDDS::ddsc spdlog::spdlog
                                               rhid_common ${CMAKE_DL_LIBS})
rhid_target_defaults(rhid_dds_cyclone)

# --- Fast DDS: fastddsgen, no -typeobject (Cyclone 0.10 rejects Fast 2.9's type information)
set(RHID_FASTDDS_GEN_FILES ${RHID_FASTDDS_GEN_DIR}/rhid.h ${RHID_FASTDDS_GEN_DIR}/rhid.cxx
                           ${RHID_FASTDDS_GEN_DIR}/rhidPubSubTypes.h ${RHID_FASTDDS_GEN_DIR}/rhidPubSubTypes.cxx)
add_custom_command(
  OUTPUT ${RHID_FASTDDS_GEN_FILES}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${RHID_FASTDDS_GEN_DIR}
  COMMAND ${RHID_FASTDDSGEN} -replace -cs -d ${RHID_FASTDDS_GEN_DIR} ${RHID_IDL}
  DEPENDS ${RHID_IDL}
  COMMENT "Generating the Fast DDS types from rhid.idl (fastddsgen)"
  VERBATIM)
# Generated code keeps its own (relaxed) warnings.
add_library(rhid_idl_fast STATIC ${RHID_FASTDDS_GEN_DIR}/rhid.cxx ${RHID_FASTDDS_GEN_DIR}/rhidPubSubTypes.cxx)
target_include_directories(rhid_idl_fast PUBLIC ${RHID_FASTDDS_GEN_DIR})
target_link_libraries(rhid_idl_fast PUBLIC fastrtps fastcdr)
target_compile_options(rhid_idl_fast PRIVATE -w)

add_library(rhid_dds_fast STATIC src/fast_participant.cpp ${RHID_DDS_GEN_DIR}/fast_convert.cpp)
target_include_directories(rhid_dds_fast PRIVATE src)
target_link_libraries(rhid_dds_fast PUBLIC rhid_dds_messages PRIVATE rhid_idl_fast fastrtps fastcdr spdlog::spdlog rhid_common
                                            ${CMAKE_DL_LIBS})
rhid_target_defaults(rhid_dds_fast)

# --- the shipped loopback configs, compiled in as the default of both backends
set(RHID_DDS_CONFIG_DIR ${RHID_SOURCE_DIR}/configs/dds)
file(READ ${RHID_DDS_CONFIG_DIR}/cyclone-loopback.xml RHID_CYCLONE_XML)
file(READ ${RHID_DDS_CONFIG_DIR}/fastdds-loopback.xml RHID_FAST_XML)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${RHID_DDS_CONFIG_DIR}/cyclone-loopback.xml ${RHID_DDS_CONFIG_DIR}/fastdds-loopback.xml)
configure_file(src/default_configs.cpp.in ${RHID_DDS_GEN_DIR}/default_configs.cpp @ONLY)

# --- the interface everyone links
add_library(rhid_dds STATIC src/participant.cpp src/qos.cpp src/topics.cpp ${RHID_DDS_GEN_DIR}/default_configs.cpp)
target_include_directories(rhid_dds PRIVATE src)
target_link_libraries(rhid_dds PUBLIC rhid_dds_messages nlohmann_json::nlohmann_json
                               PRIVATE rhid_dds_cyclone rhid_dds_fast spdlog::spdlog)
rhid_target_defaults(rhid_dds)

# --- tools
add_executable(rhid_dds_probe apps/rhid_dds_probe.cpp)
target_link_libraries(rhid_dds_probe PRIVATE rhid_dds rhid_process CLI11::CLI11)
rhid_target_defaults(rhid_dds_probe)
