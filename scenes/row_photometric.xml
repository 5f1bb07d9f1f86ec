<!-- A corridor lit by a row of 8 identical recessed troffers (troffer.ies), each its own
     photometric_point aimed down, with a side wall and a few boxes:
     photometric render scenes/row_photometric.xml -o out/row_photometric.exr -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="sampler" value="independent"/>
    <default name="scale" value="1"/>
    <default name="res" value="320"/>
    <default name="origin" value="-6.8, -1.6, 1.8"/>
    <default name="target" value="1.0, 0.5, 0.7"/>
    <integrator type="path"><integer name="max_depth" value="3"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="60"/>
        <transform name="to_world"><lookat origin="$origin" target="$target" up="0, 0, 1"/></transform>
        <sampler type="$sampler"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm"><integer name="width" value="$res"/><integer name="height" value="$res"/></film>
    </sensor>
    <bsdf type="diffuse" id="white"><rgb name="reflectance" value="0.6, 0.6, 0.6"/></bsdf>
    <bsdf type="diffuse" id="grey"><rgb name="reflectance" value="0.35, 0.35, 0.38"/></bsdf>
    <!-- floor 12 x 4 m and the wall along y = 1.5 m -->
    <shape type="rectangle"><transform name="to_world"><scale x="6" y="2"/></transform><ref id="grey"/></shape>
    <shape type="rectangle">
        <transform name="to_world"><scale x="6" y="1.5"/><rotate x="1" angle="90"/><translate y="1.5" z="1.5"/></transform>
        <ref id="white"/>
    </shape>
    <shape type="cube"><transform name="to_world"><scale x="0.3" y="0.3" z="0.4"/><translate x="-1.4" y="0.9" z="0.4"/></transform><ref id="white"/></shape>
    <shape type="cube"><transform name="to_world"><scale x="0.5" y="0.25" z="0.2"/><translate x="1.8" y="0.8" z="0.2"/></transform><ref id="white"/></shape>
    <!-- the row: 8 identical luminaires 1.2 m apart at 2.6 m; C = 0 deg (the lamps) along the corridor -->
    <emitter type="photometric_point">
        <float name="scale" value="$scale"/>
        <string name="filename" value="luminaires/troffer.ies"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="-4.2" y="0.2" z="2.6"/></transform>
    </emitter>
    <emitter type="photometric_point">
        <float name="scale" value="$scale"/>
        <string name="filename" value="luminaires/troffer.ies"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="-3.0" y="0.2" z="2.6"/></transform>
    </emitter>
    <emitter type="photometric_point">
        <float name="scale" value="$scale"/>
        <string name="filename" value="luminaires/troffer.ies"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="-1.8" y="0.2" z="2.6"/></transform>
    </emitter>
    <emitter type="photometric_point">
        <float name="scale" value="$scale"/>
        <string name="filename" value="luminaires/troffer.ies"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="-0.6" y="0.2" z="2.6"/></transform>
    </emitter>
    <emitter type="photometric_point">
        <float name="scale" value="$scale"/>
        <string name="filename" value="luminaires/troffer.ies"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="0.6" y="0.2" z="2.6"/></transform>
    </emitter>
    <emitter type="photometric_point">
        <float name="scale" value="$scale"/>
        <string name="filename" value="luminaires/troffer.ies"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="1.8" y="0.2" z="2.6"/></transform>
    </emitter>
    <emitter type="photometric_point">
        <float name="scale" value="$scale"/>
        <string name="filename" value="luminaires/troffer.ies"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="3.0" y="0.2" z="2.6"/></transform>
    </emitter>
    <emitter type="photometric_point">
        <float name="scale" value="$scale"/>
        <string name="filename" value="luminaires/troffer.ies"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="4.2" y="0.2" z="2.6"/></transform>
    </emitter>
</scene>
