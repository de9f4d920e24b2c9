<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>telecube_patches</name>
  <version>0.1.0</version>
  <description>The patched ros2-client and rustdds sources telecube_nodes builds with: `colcon build` runs patches/apply here, before the cargo build (patches/README.md says what each fix does). Installs nothing.</description>
  <maintainer email="telecube@example.org">Telecube developers</maintainer>
  <license>Apache-2.0</license>

  <export>
    <build_type>cmake</build_type>
  </export>
</package>
