<!-- A luminaire over a floor with a few objects, lit by the photometric point:
     photometric render scenes/point_photometric.xml -o out/point_photometric.exr -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="sampler" value="independent"/>
    <default name="scale" value="1"/>
    <default name="res" value="400"/>
    <default name="luminaire" value="luminaires/wallwasher.ies"/>
    <integrator type="path"><integer name="max_depth" value="3"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="55"/>
        <transform name="to_world"><lookat origin="0, -4.2, 2.6" target="0, 0.4, 0.6" up="0, 0, 1"/></transform>
        <sampler type="$sampler"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm"><integer name="width" value="$res"/><integer name="height" value="$res"/></film>
    </sensor>
    <bsdf type="diffuse" id="white"><rgb name="reflectance" value="0.6, 0.6, 0.6"/></bsdf>
    <bsdf type="diffuse" id="red"><rgb name="reflectance" value="0.6, 0.15, 0.1"/></bsdf>
    <bsdf type="diffuse" id="blue"><rgb name="reflectance" value="0.1, 0.2, 0.6"/></bsdf>
    <shape type="rectangle"><transform name="to_world"><scale value="3"/></transform><ref id="white"/></shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="3"/><rotate x="1" angle="90"/><translate y="3" z="3"/></transform>
        <ref id="white"/>
    </shape>
    <shape type="sphere"><point name="center" x="-0.9" y="0.3" z="0.45"/><float name="radius" value="0.45"/><ref id="red"/></shape>
    <shape type="cube">
        <transform name="to_world"><scale value="0.35"/><rotate z="1" angle="25"/><translate x="0.8" y="0.8" z="0.35"/></transform>
        <ref id="blue"/>
    </shape>
    <!-- up = +X puts the luminaire's C = 0° plane (local +X) towards world +Y, the back wall -->
    <emitter type="photometric_point">
            <float name="scale" value="$scale"/>
        <string name="filename" value="$luminaire"/>
        <transform name="to_world"><lookat origin="0, 0.6, 2.2" target="0, 0.6, 0" up="1, 0, 0"/></transform>
    </emitter>
</scene>
