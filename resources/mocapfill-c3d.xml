<?xml version="1.0" encoding="UTF-8"?>
<!-- shared-mime-info: what a C3D file is, so the desktop entry's MimeType= means something.
     C3D files start with the parameter block number (2 in practice) and the key byte 0x50. -->
<mime-info xmlns="http://www.freedesktop.org/standards/shared-mime-info">
  <mime-type type="application/x-c3d">
    <comment>C3D motion-capture data</comment>
    <acronym>C3D</acronym>
    <expanded-acronym>Coordinate 3D</expanded-acronym>
    <generic-icon name="application-x-generic"/>
    <glob pattern="*.c3d"/>
    <magic priority="50">
      <match type="big16" offset="0" value="0x0250"/>
    </magic>
  </mime-type>
</mime-info>
