<!-- An open-plan office lit by 48 luminaires of three files, every luminaire an isotropic point of its file's lumens (scripts/make_scenes.py).
     photometric render scenes/office_lambert.xml -o out/office_lambert.exr
     (illuminance on the work plane and lighting design: README) -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="320"/>
    <default name="sampler" value="independent"/>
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
    <!-- 24 recessed troffers on a 2 m grid, aimed down, C = 0 deg along x (2.5 x 1555 lm each) -->
    <emitter type="photometric_point" id="troffer_00"><float name="intensity" value="309.433"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="-5" y="-3" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="troffer_01"><float name="intensity" value="309.433"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="-3" y="-3" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="troffer_02"><float name="intensity" value="309.433"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="-1" y="-3" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="troffer_03"><float name="intensity" value="309.433"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="1" y="-3" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="troffer_04"><float name="intensity" value="309.433"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="3" y="-3" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="troffer_05"><float name="intensity" value="309.433"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="5" y="-3" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="troffer_06"><float name="intensity" value="309.433"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="-5" y="-1" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="troffer_07"><float name="intensity" value="309.433"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="-3" y="-1" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="troffer_08"><float name="intensity" value="309.433"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="-1" y="-1" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="troffer_09"><float name="intensity" value="309.433"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="1" y="-1" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="troffer_10"><float name="intensity" value="309.433"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="3" y="-1" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="troffer_11"><float name="intensity" value="309.433"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="5" y="-1" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="troffer_12"><float name="intensity" value="309.433"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="-5" y="1" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="troffer_13"><float name="intensity" value="309.433"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="-3" y="1" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="troffer_14"><float name="intensity" value="309.433"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="-1" y="1" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="troffer_15"><float name="intensity" value="309.433"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="1" y="1" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="troffer_16"><float name="intensity" value="309.433"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="3" y="1" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="troffer_17"><float name="intensity" value="309.433"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="5" y="1" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="troffer_18"><float name="intensity" value="309.433"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="-5" y="3" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="troffer_19"><float name="intensity" value="309.433"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="-3" y="3" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="troffer_20"><float name="intensity" value="309.433"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="-1" y="3" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="troffer_21"><float name="intensity" value="309.433"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="1" y="3" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="troffer_22"><float name="intensity" value="309.433"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="3" y="3" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="troffer_23"><float name="intensity" value="309.433"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="5" y="3" z="2.75"/></transform></emitter>
    <!-- 12 wall-washers 0.6 m from the long walls, C = 0 deg (their throw) at the wall (1210 lm each) -->
    <emitter type="photometric_point" id="washer_00"><float name="intensity" value="96.2516"/>
        <transform name="to_world"><rotate x="1" angle="180"/><rotate z="1" angle="90"/><translate x="-5" y="3.4" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="washer_01"><float name="intensity" value="96.2516"/>
        <transform name="to_world"><rotate x="1" angle="180"/><rotate z="1" angle="90"/><translate x="-3" y="3.4" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="washer_02"><float name="intensity" value="96.2516"/>
        <transform name="to_world"><rotate x="1" angle="180"/><rotate z="1" angle="90"/><translate x="-1" y="3.4" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="washer_03"><float name="intensity" value="96.2516"/>
        <transform name="to_world"><rotate x="1" angle="180"/><rotate z="1" angle="90"/><translate x="1" y="3.4" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="washer_04"><float name="intensity" value="96.2516"/>
        <transform name="to_world"><rotate x="1" angle="180"/><rotate z="1" angle="90"/><translate x="3" y="3.4" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="washer_05"><float name="intensity" value="96.2516"/>
        <transform name="to_world"><rotate x="1" angle="180"/><rotate z="1" angle="90"/><translate x="5" y="3.4" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="washer_06"><float name="intensity" value="96.2516"/>
        <transform name="to_world"><rotate x="1" angle="180"/><rotate z="1" angle="-90"/><translate x="-5" y="-3.4" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="washer_07"><float name="intensity" value="96.2516"/>
        <transform name="to_world"><rotate x="1" angle="180"/><rotate z="1" angle="-90"/><translate x="-3" y="-3.4" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="washer_08"><float name="intensity" value="96.2516"/>
        <transform name="to_world"><rotate x="1" angle="180"/><rotate z="1" angle="-90"/><translate x="-1" y="-3.4" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="washer_09"><float name="intensity" value="96.2516"/>
        <transform name="to_world"><rotate x="1" angle="180"/><rotate z="1" angle="-90"/><translate x="1" y="-3.4" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="washer_10"><float name="intensity" value="96.2516"/>
        <transform name="to_world"><rotate x="1" angle="180"/><rotate z="1" angle="-90"/><translate x="3" y="-3.4" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="washer_11"><float name="intensity" value="96.2516"/>
        <transform name="to_world"><rotate x="1" angle="180"/><rotate z="1" angle="-90"/><translate x="5" y="-3.4" z="2.75"/></transform></emitter>
    <!-- 12 narrow downlights along the central walkway (307 lm each) -->
    <emitter type="photometric_point" id="downlight_00"><float name="intensity" value="24.4026"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="-5.5" y="0" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="downlight_01"><float name="intensity" value="24.4026"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="-4.5" y="0" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="downlight_02"><float name="intensity" value="24.4026"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="-3.5" y="0" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="downlight_03"><float name="intensity" value="24.4026"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="-2.5" y="0" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="downlight_04"><float name="intensity" value="24.4026"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="-1.5" y="0" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="downlight_05"><float name="intensity" value="24.4026"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="-0.5" y="0" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="downlight_06"><float name="intensity" value="24.4026"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="0.5" y="0" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="downlight_07"><float name="intensity" value="24.4026"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="1.5" y="0" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="downlight_08"><float name="intensity" value="24.4026"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="2.5" y="0" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="downlight_09"><float name="intensity" value="24.4026"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="3.5" y="0" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="downlight_10"><float name="intensity" value="24.4026"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="4.5" y="0" z="2.75"/></transform></emitter>
    <emitter type="photometric_point" id="downlight_11"><float name="intensity" value="24.4026"/>
        <transform name="to_world"><rotate x="1" angle="180"/><translate x="5.5" y="0" z="2.75"/></transform></emitter>
</scene>
