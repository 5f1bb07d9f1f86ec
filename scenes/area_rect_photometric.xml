<!-- A photometric panel (batwing.ies) over a floor with an occluder casting a soft shadow.
     photometric render scenes/area_rect_photometric.xml -o out/area_rect_photometric.exr -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="sampler" value="independent"/>
    <default name="scale" value="1"/>
    <default name="res" value="320"/>
    <integrator type="path"><integer name="max_depth" value="3"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="50"/>
        <transform name="to_world"><lookat origin="0, -4.0, 1.25" target="0, 0.3, 0.75" up="0, 0, 1"/></transform>
        <sampler type="$sampler"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm"><integer name="width" value="$res"/><integer name="height" value="$res"/></film>
    </sensor>
    <bsdf type="diffuse" id="white"><rgb name="reflectance" value="0.6, 0.6, 0.6"/></bsdf>
    <bsdf type="diffuse" id="red"><rgb name="reflectance" value="0.6, 0.15, 0.1"/></bsdf>
    <shape type="rectangle"><transform name="to_world"><scale value="3"/></transform><ref id="white"/></shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="3"/><rotate x="1" angle="90"/><translate y="3" z="3"/></transform>
        <ref id="white"/>
    </shape>
    <!-- occluder between source and floor: a soft shadow whose penumbra is the source's size -->
    <shape type="cube">
        <transform name="to_world"><scale x="0.25" y="0.25" z="0.03"/><translate x="0.15" y="0.1" z="0.8"/></transform>
        <ref id="red"/>
    </shape>
    <!-- 0.8 x 0.4 m panel at 1.6 m facing down; its C = 0 deg plane (local +X) is world +X -->
    <shape type="rectangle">
        <transform name="to_world"><scale x="0.4" y="0.2"/><rotate x="1" angle="180"/><translate z="1.6"/></transform>
        <emitter type="photometric_area">
            <float name="scale" value="$scale"/>
            <string name="filename" value="luminaires/batwing.ies"/>
        </emitter>
    </shape>
</scene>
