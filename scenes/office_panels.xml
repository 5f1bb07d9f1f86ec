<!-- The open-plan office, its 48 luminaires as three photometric_panels meshes (scripts/make_scenes.py).
     photometric render scenes/office_panels.xml -o out/office_panels.exr -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="320"/>
    <default name="sampler" value="independent"/>
    <default name="troffer" value="luminaires/troffer.ies"/>
    <default name="washer" value="luminaires/wallwasher.ies"/>
    <default name="downlight" value="luminaires/spot.ies"/>
    <default name="mode" value="baked"/>
    <integrator type="path"><integer name="max_depth" value="3"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="70"/>
        <transform name="to_world"><lookat origin="-5.6, -3.6, 2.3" target="1.5, 1.2, 0.6" up="0, 0, 1"/></transform>
        <sampler type="$sampler"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm"><integer name="width" value="$res"/><integer name="height" value="$res"/></film>
    </sensor>
    <bsdf type="diffuse" id="floor"><rgb name="reflectance" value="0.3, 0.3, 0.3"/></bsdf>
    <bsdf type="diffuse" id="wall"><rgb name="reflectance" value="0.7, 0.7, 0.68"/></bsdf>
    <bsdf type="diffuse" id="ceiling"><rgb name="reflectance" value="0.8, 0.8, 0.8"/></bsdf>
    <bsdf type="diffuse" id="desk"><rgb name="reflectance" value="0.55, 0.42, 0.3"/></bsdf>
    <bsdf type="diffuse" id="screen"><rgb name="reflectance" value="0.25, 0.35, 0.5"/></bsdf>
    <!-- the room: 12 x 8 m, 2.8 m high, every surface facing in -->
    <shape type="rectangle"><transform name="to_world"><scale x="6" y="4"/><translate x="0" y="0" z="0"/></transform><ref id="floor"/></shape>
    <shape type="rectangle"><transform name="to_world"><scale x="6" y="4"/><rotate x="1" angle="180"/><translate x="0" y="0" z="2.8"/></transform><ref id="ceiling"/></shape>
    <shape type="rectangle"><transform name="to_world"><scale x="6" y="1.4"/><rotate x="1" angle="90"/><translate x="0" y="4" z="1.4"/></transform><ref id="wall"/></shape>
    <shape type="rectangle"><transform name="to_world"><scale x="6" y="1.4"/><rotate x="1" angle="-90"/><translate x="0" y="-4" z="1.4"/></transform><ref id="wall"/></shape>
    <shape type="rectangle"><transform name="to_world"><scale x="1.4" y="4"/><rotate y="1" angle="-90"/><translate x="6" y="0" z="1.4"/></transform><ref id="wall"/></shape>
    <shape type="rectangle"><transform name="to_world"><scale x="1.4" y="4"/><rotate y="1" angle="90"/><translate x="-6" y="0" z="1.4"/></transform><ref id="wall"/></shape>
    <!-- four clusters of three facing desk pairs, 1.05 m partitions (0.3 m desk screens) between the facing desks -->
    <shape type="cube"><transform name="to_world"><scale x="0.78" y="0.39" z="0.015"/><translate x="-4.6" y="-1.59" z="0.735"/></transform><ref id="desk"/></shape>
    <shape type="cube"><transform name="to_world"><scale x="0.78" y="0.39" z="0.015"/><translate x="-4.6" y="-2.41" z="0.735"/></transform><ref id="desk"/></shape>
    <shape type="cube"><transform name="to_world"><scale x="0.78" y="0.39" z="0.015"/><translate x="-3" y="-1.59" z="0.735"/></transform><ref id="desk"/></shape>
    <shape type="cube"><transform name="to_world"><scale x="0.78" y="0.39" z="0.015"/><translate x="-3" y="-2.41" z="0.735"/></transform><ref id="desk"/></shape>
    <shape type="cube"><transform name="to_world"><scale x="0.78" y="0.39" z="0.015"/><translate x="-1.4" y="-1.59" z="0.735"/></transform><ref id="desk"/></shape>
    <shape type="cube"><transform name="to_world"><scale x="0.78" y="0.39" z="0.015"/><translate x="-1.4" y="-2.41" z="0.735"/></transform><ref id="desk"/></shape>
    <shape type="cube"><transform name="to_world"><scale x="2.4" y="0.015" z="0.525"/><translate x="-3" y="-2" z="0.525"/></transform><ref id="screen"/></shape>
    <shape type="cube"><transform name="to_world"><scale x="0.78" y="0.39" z="0.015"/><translate x="-4.6" y="2.41" z="0.735"/></transform><ref id="desk"/></shape>
    <shape type="cube"><transform name="to_world"><scale x="0.78" y="0.39" z="0.015"/><translate x="-4.6" y="1.59" z="0.735"/></transform><ref id="desk"/></shape>
    <shape type="cube"><transform name="to_world"><scale x="0.78" y="0.39" z="0.015"/><translate x="-3" y="2.41" z="0.735"/></transform><ref id="desk"/></shape>
    <shape type="cube"><transform name="to_world"><scale x="0.78" y="0.39" z="0.015"/><translate x="-3" y="1.59" z="0.735"/></transform><ref id="desk"/></shape>
    <shape type="cube"><transform name="to_world"><scale x="0.78" y="0.39" z="0.015"/><translate x="-1.4" y="2.41" z="0.735"/></transform><ref id="desk"/></shape>
    <shape type="cube"><transform name="to_world"><scale x="0.78" y="0.39" z="0.015"/><translate x="-1.4" y="1.59" z="0.735"/></transform><ref id="desk"/></shape>
    <shape type="cube"><transform name="to_world"><scale x="2.4" y="0.015" z="0.525"/><translate x="-3" y="2" z="0.525"/></transform><ref id="screen"/></shape>
    <shape type="cube"><transform name="to_world"><scale x="0.78" y="0.39" z="0.015"/><translate x="1.4" y="-1.59" z="0.735"/></transform><ref id="desk"/></shape>
    <shape type="cube"><transform name="to_world"><scale x="0.78" y="0.39" z="0.015"/><translate x="1.4" y="-2.41" z="0.735"/></transform><ref id="desk"/></shape>
    <shape type="cube"><transform name="to_world"><scale x="0.78" y="0.39" z="0.015"/><translate x="3" y="-1.59" z="0.735"/></transform><ref id="desk"/></shape>
    <shape type="cube"><transform name="to_world"><scale x="0.78" y="0.39" z="0.015"/><translate x="3" y="-2.41" z="0.735"/></transform><ref id="desk"/></shape>
    <shape type="cube"><transform name="to_world"><scale x="0.78" y="0.39" z="0.015"/><translate x="4.6" y="-1.59" z="0.735"/></transform><ref id="desk"/></shape>
    <shape type="cube"><transform name="to_world"><scale x="0.78" y="0.39" z="0.015"/><translate x="4.6" y="-2.41" z="0.735"/></transform><ref id="desk"/></shape>
    <shape type="cube"><transform name="to_world"><scale x="2.4" y="0.015" z="0.525"/><translate x="3" y="-2" z="0.525"/></transform><ref id="screen"/></shape>
    <shape type="cube"><transform name="to_world"><scale x="0.78" y="0.39" z="0.015"/><translate x="1.4" y="2.41" z="0.735"/></transform><ref id="desk"/></shape>
    <shape type="cube"><transform name="to_world"><scale x="0.78" y="0.39" z="0.015"/><translate x="1.4" y="1.59" z="0.735"/></transform><ref id="desk"/></shape>
    <shape type="cube"><transform name="to_world"><scale x="0.78" y="0.39" z="0.015"/><translate x="3" y="2.41" z="0.735"/></transform><ref id="desk"/></shape>
    <shape type="cube"><transform name="to_world"><scale x="0.78" y="0.39" z="0.015"/><translate x="3" y="1.59" z="0.735"/></transform><ref id="desk"/></shape>
    <shape type="cube"><transform name="to_world"><scale x="0.78" y="0.39" z="0.015"/><translate x="4.6" y="2.41" z="0.735"/></transform><ref id="desk"/></shape>
    <shape type="cube"><transform name="to_world"><scale x="0.78" y="0.39" z="0.015"/><translate x="4.6" y="1.59" z="0.735"/></transform><ref id="desk"/></shape>
    <shape type="cube"><transform name="to_world"><scale x="2.4" y="0.015" z="0.525"/><translate x="3" y="2" z="0.525"/></transform><ref id="screen"/></shape>
    <!-- 24 troffer panels of 0.6 x 0.6 m, one mesh and one emitter -->
    <shape type="ply" id="troffers"><string name="filename" value="office_panels_troffer.ply"/><bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.8, 0.8"/></bsdf>
        <emitter type="photometric_panels"><string name="filename" value="$troffer"/><string name="mode" value="$mode"/><string name="dimming" value="2.5 2.5 2.5 2.5 2.5 2.5 2.5 2.5 2.5 2.5 2.5 2.5 2.5 2.5 2.5 2.5 2.5 2.5 2.5 2.5 2.5 2.5 2.5 2.5"/></emitter></shape>
    <!-- 12 washer panels of 0.2 x 0.2 m, one mesh and one emitter -->
    <shape type="ply" id="washers"><string name="filename" value="office_panels_washer.ply"/><bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.8, 0.8"/></bsdf>
        <emitter type="photometric_panels"><string name="filename" value="$washer"/><string name="mode" value="$mode"/><string name="dimming" value="1 1 1 1 1 1 1 1 1 1 1 1"/></emitter></shape>
    <!-- 12 downlight panels of 0.2 x 0.2 m, one mesh and one emitter -->
    <shape type="ply" id="downlights"><string name="filename" value="office_panels_downlight.ply"/><bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.8, 0.8"/></bsdf>
        <emitter type="photometric_panels"><string name="filename" value="$downlight"/><string name="mode" value="$mode"/><string name="dimming" value="1 1 1 1 1 1 1 1 1 1 1 1"/></emitter></shape>
</scene>
