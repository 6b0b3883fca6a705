# Repoint include paths of imported targets that the PyPI ROS 2 wheels export.
#
# Why: the wheels (ros-python-wheels, manylinux) were built under
# /opt/python/cp312-cp312/..., and their exported CMake targets (for example
# std_msgs::std_msgs__rosidl_generator_py) still name that Python's include dir
# and NumPy's include dir. CMake refuses to generate when an imported target's
# INTERFACE_INCLUDE_DIRECTORIES names a path that does not exist ("Imported
# target ... includes non-existent path"), and no policy switches that off.
#
# How: defer (cmake_language(DEFER), CMake >= 3.21) to the end of this
# directory's configure, when every find_package() has created its imported
# targets, and replace each /opt/python/... include dir with the matching dir of
# the Python that builds this package (Python3_INCLUDE_DIRS,
# Python3_NumPy_INCLUDE_DIRS). Targets without such paths are untouched, so on an
# apt-installed ROS 2 this is a no-op. No file outside the build tree is changed.

if(CMAKE_VERSION VERSION_LESS 3.21)
  message(FATAL_ERROR "touch_msgs needs CMake >= 3.21 (cmake_language(DEFER)); found ${CMAKE_VERSION}")
endif()

set(TOUCH_MSGS_WHEEL_BUILD_PREFIX "/opt/python/" CACHE STRING
  "Path prefix of the wheel build machine's Python found in exported include dirs")

function(_touch_msgs_collect_imported_targets dir out_var)
  get_property(targets DIRECTORY "${dir}" PROPERTY IMPORTED_TARGETS)
  get_property(subdirs DIRECTORY "${dir}" PROPERTY SUBDIRECTORIES)
  foreach(sub IN LISTS subdirs)
    _touch_msgs_collect_imported_targets("${sub}" sub_targets)
    list(APPEND targets ${sub_targets})
  endforeach()
  set(${out_var} ${targets} PARENT_SCOPE)
endfunction()

function(_touch_msgs_fix_wheel_includes)
  _touch_msgs_collect_imported_targets("${CMAKE_SOURCE_DIR}" targets)
  set(affected "")
  foreach(tgt IN LISTS targets)
    get_target_property(dirs ${tgt} INTERFACE_INCLUDE_DIRECTORIES)
    if(dirs AND dirs MATCHES "${TOUCH_MSGS_WHEEL_BUILD_PREFIX}")
      list(APPEND affected ${tgt})
    endif()
  endforeach()
  if(NOT affected)
    return()
  endif()

  # Python3 with NumPy of the interpreter that runs the generators.
  if(NOT Python3_INCLUDE_DIRS OR NOT Python3_NumPy_INCLUDE_DIRS)
    find_package(Python3 REQUIRED COMPONENTS Interpreter Development NumPy)
  endif()
  if(NOT Python3_INCLUDE_DIRS OR NOT Python3_NumPy_INCLUDE_DIRS)
    message(FATAL_ERROR "touch_msgs: could not find this machine's Python include dir "
      "(${Python3_INCLUDE_DIRS}) or NumPy include dir (${Python3_NumPy_INCLUDE_DIRS}) "
      "to replace the wheels' ${TOUCH_MSGS_WHEEL_BUILD_PREFIX} paths")
  endif()

  foreach(tgt IN LISTS affected)
    get_target_property(dirs ${tgt} INTERFACE_INCLUDE_DIRECTORIES)
    set(fixed "")
    foreach(d IN LISTS dirs)
      string(FIND "${d}" "${TOUCH_MSGS_WHEEL_BUILD_PREFIX}" pos)
      if(pos EQUAL -1)
        list(APPEND fixed "${d}")
      elseif(d MATCHES "numpy/(_core|core)/include$")
        list(APPEND fixed ${Python3_NumPy_INCLUDE_DIRS})
      elseif(d MATCHES "/include/python3\\.[0-9]+$")
        list(APPEND fixed ${Python3_INCLUDE_DIRS})
      else()
        message(FATAL_ERROR "touch_msgs: imported target ${tgt} names the unknown "
          "wheel build path '${d}'; extend cmake/touch_msgs_fix_wheel_includes.cmake")
      endif()
    endforeach()
    list(REMOVE_DUPLICATES fixed)
    set_property(TARGET ${tgt} PROPERTY INTERFACE_INCLUDE_DIRECTORIES "${fixed}")
  endforeach()
  list(LENGTH affected n)
  message(STATUS "touch_msgs: repointed ${TOUCH_MSGS_WHEEL_BUILD_PREFIX}... include dirs of ${n} imported targets "
    "to ${Python3_INCLUDE_DIRS};${Python3_NumPy_INCLUDE_DIRS}")
endfunction()

cmake_language(DEFER DIRECTORY "${CMAKE_SOURCE_DIR}" CALL _touch_msgs_fix_wheel_includes)
