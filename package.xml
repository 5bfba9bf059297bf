<?xml version="1.0" encoding="UTF-8" standalone="no" ?>
<package format="1" xmlns="https://wiki.freecad.org/Package_Metadata">
  <name>Origami</name>
  <description>Design origami and polyhedral surfaces that can move (shaky or rigid-foldable) with Tachi's reciprocal-figure method, and turn them into thick panels, crease-pattern DXF/SVG and STEP parts.</description>
  <version>0.1.0</version>
  <date>2026-12-13</date>
  <maintainer email="maintainers@freecad-origami.invalid">freecad-origami developers</maintainer>
  <license file="LICENSE">LGPL-2.1-or-later</license>
  <icon>resources/icons/Origami_Workbench.svg</icon>
  <content>
    <workbench>
      <name>Origami</name>
      <classname>OrigamiWorkbench</classname>
      <subdirectory>./</subdirectory>
      <icon>resources/icons/Origami_Workbench.svg</icon>
      <freecadmin>0.20.0</freecadmin>
      <depend type="python">numpy</depend>
      <depend type="python">scipy</depend>
      <depend type="python">ezdxf</depend>
      <tag>origami</tag>
      <tag>rigid origami</tag>
      <tag>deployable structures</tag>
      <tag>crease pattern</tag>
    </workbench>
  </content>
</package>
