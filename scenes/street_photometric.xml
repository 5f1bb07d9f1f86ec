<!-- A street lit by 20 pole luminaires, photometric luminaires (scripts/make_scenes.py).
     photometric render scenes/street_photometric.xml -o out/street_photometric.exr
     (illuminance on the road and lighting design: README) -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="320"/>
    <default name="sampler" value="independent"/>
    <default name="lantern" value="luminaires/road.ies"/>
    <default name="mode" value="baked"/>
    <integrator type="path"><integer name="max_depth" value="3"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world"><lookat origin="-12, 2.5, 1.6" target="60, 3.5, 0" up="0, 0, 1"/></transform>
        <sampler type="$sampler"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm"><integer name="width" value="$res"/><integer name="height" value="$res"/></film>
    </sensor>
    <bsdf type="diffuse" id="asphalt"><rgb name="reflectance" value="0.08, 0.08, 0.08"/></bsdf>
    <bsdf type="diffuse" id="pavement"><rgb name="reflectance" value="0.25, 0.25, 0.24"/></bsdf>
    <bsdf type="diffuse" id="grass"><rgb name="reflectance" value="0.06, 0.12, 0.04"/></bsdf>
    <bsdf type="diffuse" id="pole"><rgb name="reflectance" value="0.4, 0.4, 0.42"/></bsdf>
    <!-- the road: y in [0, 7] m along x, pavements of 2 m, grass beyond -->
    <shape type="rectangle"><transform name="to_world"><scale x="325" y="3.5"/><translate x="285" y="3.5" z="0"/></transform><ref id="asphalt"/></shape>
    <shape type="rectangle"><transform name="to_world"><scale x="325" y="1"/><translate x="285" y="-1" z="0.01"/></transform><ref id="pavement"/></shape>
    <shape type="rectangle"><transform name="to_world"><scale x="325" y="1"/><translate x="285" y="8" z="0.01"/></transform><ref id="pavement"/></shape>
    <shape type="rectangle"><transform name="to_world"><scale x="325" y="20"/><translate x="285" y="-22" z="0"/></transform><ref id="grass"/></shape>
    <shape type="rectangle"><transform name="to_world"><scale x="325" y="20"/><translate x="285" y="29" z="0"/></transform><ref id="grass"/></shape>
    <!-- 20 poles 30 m apart at y = -1 m, 8 m high, lanterns 1.5 m out over the road, C = 90 deg across it (7 x 1753 lm each) -->
    <shape type="cylinder"><float name="radius" value="0.08"/><point name="p0" x="0" y="-1" z="0"/><point name="p1" x="0" y="-1" z="8"/><ref id="pole"/></shape>
    <emitter type="photometric_point" id="pole_00"><float name="scale" value="7"/><string name="filename" value="$lantern"/><string name="mode" value="$mode"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="0" y="0.5" z="8"/></transform></emitter>
    <shape type="cylinder"><float name="radius" value="0.08"/><point name="p0" x="30" y="-1" z="0"/><point name="p1" x="30" y="-1" z="8"/><ref id="pole"/></shape>
    <emitter type="photometric_point" id="pole_01"><float name="scale" value="7"/><string name="filename" value="$lantern"/><string name="mode" value="$mode"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="30" y="0.5" z="8"/></transform></emitter>
    <shape type="cylinder"><float name="radius" value="0.08"/><point name="p0" x="60" y="-1" z="0"/><point name="p1" x="60" y="-1" z="8"/><ref id="pole"/></shape>
    <emitter type="photometric_point" id="pole_02"><float name="scale" value="7"/><string name="filename" value="$lantern"/><string name="mode" value="$mode"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="60" y="0.5" z="8"/></transform></emitter>
    <shape type="cylinder"><float name="radius" value="0.08"/><point name="p0" x="90" y="-1" z="0"/><point name="p1" x="90" y="-1" z="8"/><ref id="pole"/></shape>
    <emitter type="photometric_point" id="pole_03"><float name="scale" value="7"/><string name="filename" value="$lantern"/><string name="mode" value="$mode"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="90" y="0.5" z="8"/></transform></emitter>
    <shape type="cylinder"><float name="radius" value="0.08"/><point name="p0" x="120" y="-1" z="0"/><point name="p1" x="120" y="-1" z="8"/><ref id="pole"/></shape>
    <emitter type="photometric_point" id="pole_04"><float name="scale" value="7"/><string name="filename" value="$lantern"/><string name="mode" value="$mode"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="120" y="0.5" z="8"/></transform></emitter>
    <shape type="cylinder"><float name="radius" value="0.08"/><point name="p0" x="150" y="-1" z="0"/><point name="p1" x="150" y="-1" z="8"/><ref id="pole"/></shape>
    <emitter type="photometric_point" id="pole_05"><float name="scale" value="7"/><string name="filename" value="$lantern"/><string name="mode" value="$mode"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="150" y="0.5" z="8"/></transform></emitter>
    <shape type="cylinder"><float name="radius" value="0.08"/><point name="p0" x="180" y="-1" z="0"/><point name="p1" x="180" y="-1" z="8"/><ref id="pole"/></shape>
    <emitter type="photometric_point" id="pole_06"><float name="scale" value="7"/><string name="filename" value="$lantern"/><string name="mode" value="$mode"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="180" y="0.5" z="8"/></transform></emitter>
    <shape type="cylinder"><float name="radius" value="0.08"/><point name="p0" x="210" y="-1" z="0"/><point name="p1" x="210" y="-1" z="8"/><ref id="pole"/></shape>
    <emitter type="photometric_point" id="pole_07"><float name="scale" value="7"/><string name="filename" value="$lantern"/><string name="mode" value="$mode"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="210" y="0.5" z="8"/></transform></emitter>
    <shape type="cylinder"><float name="radius" value="0.08"/><point name="p0" x="240" y="-1" z="0"/><point name="p1" x="240" y="-1" z="8"/><ref id="pole"/></shape>
    <emitter type="photometric_point" id="pole_08"><float name="scale" value="7"/><string name="filename" value="$lantern"/><string name="mode" value="$mode"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="240" y="0.5" z="8"/></transform></emitter>
    <shape type="cylinder"><float name="radius" value="0.08"/><point name="p0" x="270" y="-1" z="0"/><point name="p1" x="270" y="-1" z="8"/><ref id="pole"/></shape>
    <emitter type="photometric_point" id="pole_09"><float name="scale" value="7"/><string name="filename" value="$lantern"/><string name="mode" value="$mode"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="270" y="0.5" z="8"/></transform></emitter>
    <shape type="cylinder"><float name="radius" value="0.08"/><point name="p0" x="300" y="-1" z="0"/><point name="p1" x="300" y="-1" z="8"/><ref id="pole"/></shape>
    <emitter type="photometric_point" id="pole_10"><float name="scale" value="7"/><string name="filename" value="$lantern"/><string name="mode" value="$mode"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="300" y="0.5" z="8"/></transform></emitter>
    <shape type="cylinder"><float name="radius" value="0.08"/><point name="p0" x="330" y="-1" z="0"/><point name="p1" x="330" y="-1" z="8"/><ref id="pole"/></shape>
    <emitter type="photometric_point" id="pole_11"><float name="scale" value="7"/><string name="filename" value="$lantern"/><string name="mode" value="$mode"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="330" y="0.5" z="8"/></transform></emitter>
    <shape type="cylinder"><float name="radius" value="0.08"/><point name="p0" x="360" y="-1" z="0"/><point name="p1" x="360" y="-1" z="8"/><ref id="pole"/></shape>
    <emitter type="photometric_point" id="pole_12"><float name="scale" value="7"/><string name="filename" value="$lantern"/><string name="mode" value="$mode"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="360" y="0.5" z="8"/></transform></emitter>
    <shape type="cylinder"><float name="radius" value="0.08"/><point name="p0" x="390" y="-1" z="0"/><point name="p1" x="390" y="-1" z="8"/><ref id="pole"/></shape>
    <emitter type="photometric_point" id="pole_13"><float name="scale" value="7"/><string name="filename" value="$lantern"/><string name="mode" value="$mode"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="390" y="0.5" z="8"/></transform></emitter>
    <shape type="cylinder"><float name="radius" value="0.08"/><point name="p0" x="420" y="-1" z="0"/><point name="p1" x="420" y="-1" z="8"/><ref id="pole"/></shape>
    <emitter type="photometric_point" id="pole_14"><float name="scale" value="7"/><string name="filename" value="$lantern"/><string name="mode" value="$mode"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="420" y="0.5" z="8"/></transform></emitter>
    <shape type="cylinder"><float name="radius" value="0.08"/><point name="p0" x="450" y="-1" z="0"/><point name="p1" x="450" y="-1" z="8"/><ref id="pole"/></shape>
    <emitter type="photometric_point" id="pole_15"><float name="scale" value="7"/><string name="filename" value="$lantern"/><string name="mode" value="$mode"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="450" y="0.5" z="8"/></transform></emitter>
    <shape type="cylinder"><float name="radius" value="0.08"/><point name="p0" x="480" y="-1" z="0"/><point name="p1" x="480" y="-1" z="8"/><ref id="pole"/></shape>
    <emitter type="photometric_point" id="pole_16"><float name="scale" value="7"/><string name="filename" value="$lantern"/><string name="mode" value="$mode"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="480" y="0.5" z="8"/></transform></emitter>
    <shape type="cylinder"><float name="radius" value="0.08"/><point name="p0" x="510" y="-1" z="0"/><point name="p1" x="510" y="-1" z="8"/><ref id="pole"/></shape>
    <emitter type="photometric_point" id="pole_17"><float name="scale" value="7"/><string name="filename" value="$lantern"/><string name="mode" value="$mode"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="510" y="0.5" z="8"/></transform></emitter>
    <shape type="cylinder"><float name="radius" value="0.08"/><point name="p0" x="540" y="-1" z="0"/><point name="p1" x="540" y="-1" z="8"/><ref id="pole"/></shape>
    <emitter type="photometric_point" id="pole_18"><float name="scale" value="7"/><string name="filename" value="$lantern"/><string name="mode" value="$mode"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="540" y="0.5" z="8"/></transform></emitter>
    <shape type="cylinder"><float name="radius" value="0.08"/><point name="p0" x="570" y="-1" z="0"/><point name="p1" x="570" y="-1" z="8"/><ref id="pole"/></shape>
    <emitter type="photometric_point" id="pole_19"><float name="scale" value="7"/><string name="filename" value="$lantern"/><string name="mode" value="$mode"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="570" y="0.5" z="8"/></transform></emitter>
</scene>
