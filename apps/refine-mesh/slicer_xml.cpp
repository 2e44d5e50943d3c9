#include "slicer_xml.h"

namespace refine {

// Slicer passes flags as --flag value and booleans as bare flags, volumes as temporary .nrrd
// and models as files of the listed extension, in LPS tagged SPACE=LPS; the indexed
// parameters are the positional VOLUME and MESH.
std::string slicer_module_xml() {
  return R"(<?xml version="1.0" encoding="utf-8"?>
<executable>
  <category>Surface Models</category>
  <title>Refine Mesh</title>
  <description><![CDATA[Moves a coarse triangle mesh onto the grey-value edges of the scan it came from (scale-space edge detection, accurate to a small fraction of a voxel) and improves its triangles (edge swaps, centroid smoothing, optional remeshing) until a target mean quality is reached.]]></description>
  <version>)" REFINE_VERSION R"(</version>
  <license>see the project's README</license>
  <contributor>refine-mesh developers</contributor>
  <parameters>
    <label>Input and output</label>
    <image>
      <name>volume</name>
      <label>Scan</label>
      <channel>input</channel>
      <index>0</index>
      <description><![CDATA[The grey-scale volume the mesh was made from.]]></description>
    </image>
    <geometry fileExtensions=".ply">
      <name>mesh</name>
      <label>Initial model</label>
      <channel>input</channel>
      <index>1</index>
      <description><![CDATA[The coarse initial mesh, within the region of capture of the true boundary.]]></description>
    </geometry>
    <geometry fileExtensions=".vtk">
      <name>output</name>
      <label>Refined model</label>
      <channel>output</channel>
      <longflag>output</longflag>
      <description><![CDATA[The refined mesh, with per-vertex and per-triangle quality arrays.]]></description>
    </geometry>
    <file fileExtensions=".json">
      <name>report</name>
      <label>Report</label>
      <channel>output</channel>
      <longflag>report</longflag>
      <description><![CDATA[Optional JSON report: parameters, every step, histograms.]]></description>
    </file>
  </parameters>
  <parameters>
    <label>Targets</label>
    <float>
      <name>quality</name>
      <label>Target mean quality</label>
      <longflag>quality</longflag>
      <default>0.8</default>
      <constraints><minimum>0.01</minimum><maximum>0.99</maximum><step>0.01</step></constraints>
      <description><![CDATA[Mean q_area to reach (1 = equilateral triangles).]]></description>
    </float>
    <float>
      <name>minAngle</name>
      <label>Minimum angle (degrees)</label>
      <longflag>min-angle</longflag>
      <default>0</default>
      <constraints><minimum>0</minimum><maximum>59</maximum><step>1</step></constraints>
      <description><![CDATA[Also require every triangle's smallest angle to reach this; 0 for none.]]></description>
    </float>
    <boolean>
      <name>remesh</name>
      <label>Control the resolution</label>
      <longflag>remesh</longflag>
      <default>false</default>
      <description><![CDATA[Split long and collapse short edges towards the target edge length.]]></description>
    </boolean>
    <float>
      <name>edgeLength</name>
      <label>Target edge length (mm)</label>
      <longflag>edge-length</longflag>
      <default>0</default>
      <description><![CDATA[With remeshing; 0 uses the initial mesh's mean edge length.]]></description>
    </float>
  </parameters>
  <parameters advanced="true">
    <label>Edge detection</label>
    <float>
      <name>maxDistance</name>
      <label>Region of capture (mm)</label>
      <longflag>max-distance</longflag>
      <default>0</default>
      <description><![CDATA[Largest distance between the initial mesh and the true boundary; 0 for 3 voxel lengths.]]></description>
    </float>
    <string>
      <name>psf</name>
      <label>Point-spread function sigma (mm)</label>
      <longflag>psf</longflag>
      <default>auto</default>
      <description><![CDATA[The scanner's blur (Gaussian sigma, mm) for the curvature and bias corrections: auto (estimated from the image), one sigma, or X,Y,Z along the grid axes.]]></description>
    </string>
    <string-enumeration>
      <name>polarity</name>
      <label>Polarity</label>
      <longflag>polarity</longflag>
      <default>auto</default>
      <element>auto</element>
      <element>bright-inside</element>
      <element>dark-inside</element>
      <description><![CDATA[Which side of the model is bright; auto votes with the image.]]></description>
    </string-enumeration>
    <string-enumeration>
      <name>edgeMode</name>
      <label>Edge detector</label>
      <longflag>edge-mode</longflag>
      <default>accurate</default>
      <element>accurate</element>
      <element>paper</element>
      <description><![CDATA[accurate: sub-voxel with curvature and bias corrections; paper: the paper's rule.]]></description>
    </string-enumeration>
    <float>
      <name>maxDeviation</name>
      <label>Adaptive sizing: max deviation (mm)</label>
      <longflag>max-deviation</longflag>
      <default>0</default>
      <description><![CDATA[With remeshing: smaller triangles where the surface bends; 0 for uniform sizes.]]></description>
    </float>
    <string-enumeration>
      <name>smoothing</name>
      <label>Smoothing</label>
      <longflag>smoothing</longflag>
      <default>default</default>
      <element>default</element>
      <element>centroid</element>
      <element>laplacian</element>
      <element>tangential</element>
      <description><![CDATA[The smoother of the protocol; default: centroid, or tangential with remeshing.]]></description>
    </string-enumeration>
    <integer>
      <name>maxCycles</name>
      <label>Maximum cycles</label>
      <longflag>max-cycles</longflag>
      <default>30</default>
      <description><![CDATA[Give up after this many ED/ES/S cycles.]]></description>
    </integer>
    <integer>
      <name>threads</name>
      <label>Threads</label>
      <longflag>threads</longflag>
      <default>0</default>
      <description><![CDATA[0 uses all cores; results do not depend on it.]]></description>
    </integer>
  </parameters>
</executable>
)";
}

}  // namespace refine
