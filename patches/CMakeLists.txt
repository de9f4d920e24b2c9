# `colcon build` builds this before telecube_nodes (its build_depend): it runs
# patches/apply, which makes patches/build/ (the [patch.crates-io] sources of
# the workspace Cargo.toml) from the pristine crates and our fixes, and does
# nothing when they are up to date. Outside colcon, run patches/apply itself.
cmake_minimum_required(VERSION 3.14)
project(telecube_patches NONE)
execute_process(
  COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/apply"
  RESULT_VARIABLE applied)
if(NOT applied EQUAL 0)
  message(FATAL_ERROR "patches/apply failed (${applied}): see above")
endif()
# And at every build, so a `git pull` that changes a patch and an incremental
# `colcon build` rebuild patches/build/ (apply does nothing when up to date).
add_custom_target(apply ALL COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/apply" VERBATIM)
# Nothing to install but the package's manifest, so colcon and ament find it.
install(FILES package.xml DESTINATION share/telecube_patches)
