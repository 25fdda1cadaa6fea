# Generates C, C++, Java and Python from every .lcm file here, into the build tree only.
file(GLOB HANDEYE_LCM_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.lcm)
list(SORT HANDEYE_LCM_FILES)
set(gen ${CMAKE_BINARY_DIR}/lcmtypes)
set(c_srcs)
set(c_hdrs)
set(cpp_hdrs)
set(java_srcs)
set(py_srcs)
set(names)
foreach(f ${HANDEYE_LCM_FILES})
  get_filename_component(n ${f} NAME_WE)
  list(APPEND names ${n})
  list(APPEND c_srcs ${gen}/c/handeye_${n}.c)
  list(APPEND c_hdrs ${gen}/c/lcmtypes/handeye_${n}.h)
  list(APPEND cpp_hdrs ${gen}/cpp/handeye/${n}.hpp)
  list(APPEND java_srcs ${gen}/java/handeye/${n}.java)
  list(APPEND py_srcs ${gen}/python/handeye/${n}.py)
endforeach()
list(LENGTH names n_types)
set(HANDEYE_LCM_TYPE_COUNT ${n_types} CACHE INTERNAL "number of handeye LCM types")

add_custom_command(
  OUTPUT ${c_srcs} ${c_hdrs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${gen}/c/lcmtypes
  COMMAND ${LCM_GEN} --c --c-cpath ${gen}/c --c-hpath ${gen}/c/lcmtypes --cinclude lcmtypes ${HANDEYE_LCM_FILES}
  DEPENDS ${HANDEYE_LCM_FILES}
  COMMENT "lcm-gen: C types")
add_custom_command(
  OUTPUT ${cpp_hdrs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${gen}/cpp
  COMMAND ${LCM_GEN} --cpp --cpp-std c++11 --cpp-hpath ${gen}/cpp ${HANDEYE_LCM_FILES}
  DEPENDS ${HANDEYE_LCM_FILES}
  COMMENT "lcm-gen: C++ types")
add_custom_command(
  OUTPUT ${py_srcs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${gen}/python
  COMMAND ${LCM_GEN} --python --ppath ${gen}/python ${HANDEYE_LCM_FILES}
  DEPENDS ${HANDEYE_LCM_FILES}
  COMMENT "lcm-gen: Python types")

add_library(handeye_lcmtypes STATIC ${c_srcs})
target_include_directories(handeye_lcmtypes PUBLIC ${gen}/c)
target_compile_options(handeye_lcmtypes PRIVATE -w)
target_link_libraries(handeye_lcmtypes PUBLIC lcm::lcm)
set_target_properties(handeye_lcmtypes PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_custom_target(handeye_lcmtypes_cpp ALL DEPENDS ${cpp_hdrs})
add_library(handeye_lcmtypes_cpp_if INTERFACE)
target_include_directories(handeye_lcmtypes_cpp_if INTERFACE ${gen}/cpp)
target_link_libraries(handeye_lcmtypes_cpp_if INTERFACE lcm::lcm)
add_dependencies(handeye_lcmtypes_cpp_if handeye_lcmtypes_cpp)
add_custom_target(handeye_lcmtypes_py ALL DEPENDS ${py_srcs})

if(HANDEYE_JAVA)
  find_package(Java 1.8 REQUIRED COMPONENTS Development)
  include(UseJava)
  set(LCM_JAR /usr/share/java/lcm.jar)
  add_custom_command(
    OUTPUT ${java_srcs}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${gen}/java
    COMMAND ${LCM_GEN} --java --jpath ${gen}/java ${HANDEYE_LCM_FILES}
    DEPENDS ${HANDEYE_LCM_FILES}
    COMMENT "lcm-gen: Java types")
  set(CMAKE_JAVA_COMPILE_FLAGS -nowarn)
  add_jar(handeye_lcmtypes_jar SOURCES ${java_srcs} INCLUDE_JARS ${LCM_JAR}
    OUTPUT_NAME handeye_lcmtypes OUTPUT_DIR ${CMAKE_BINARY_DIR}/share/java)
endif()
