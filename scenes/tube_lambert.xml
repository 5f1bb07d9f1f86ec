<!-- The same tube as a Lambertian source of the same lumens (2399.1 lm from its 0.1508 m2 side).
     photometric render scenes/tube_lambert.xml -o out/tube_lambert.exr -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="320"/>
    <default name="sampler" value="independent"/>
    <default name="scale" value="1"/>
    <integrator type="path"><integer name="max_depth" value="3"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="50"/>
        <transform name="to_world"><lookat origin="0.3, -3.6, 1.5" target="0, 0.3, 0.8" up="0, 0, 1"/></transform>
        <sampler type="$sampler"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm"><integer name="width" value="$res"/><integer name="height" value="$res"/></film>
    </sensor>
    <bsdf type="diffuse" id="white"><rgb name="reflectance" value="0.6, 0.6, 0.6"/></bsdf>
    <bsdf type="diffuse" id="wood"><rgb name="reflectance" value="0.45, 0.3, 0.18"/></bsdf>
    <shape type="rectangle"><transform name="to_world"><scale value="3"/></transform><ref id="white"/></shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="3"/><rotate x="1" angle="90"/><translate y="3" z="3"/></transform>
        <ref id="white"/>
    </shape>
    <!-- a table: 1.2 x 0.8 m top at 0.75 m on four legs -->
    <shape type="cube"><transform name="to_world"><scale x="0.6" y="0.4" z="0.02"/><translate z="0.75"/></transform><ref id="wood"/></shape>
    <shape type="cube"><transform name="to_world"><scale x="0.03" y="0.03" z="0.365"/><translate x="-0.55" y="-0.35" z="0.365"/></transform><ref id="wood"/></shape>
    <shape type="cube"><transform name="to_world"><scale x="0.03" y="0.03" z="0.365"/><translate x="0.55" y="-0.35" z="0.365"/></transform><ref id="wood"/></shape>
    <shape type="cube"><transform name="to_world"><scale x="0.03" y="0.03" z="0.365"/><translate x="-0.55" y="0.35" z="0.365"/></transform><ref id="wood"/></shape>
    <shape type="cube"><transform name="to_world"><scale x="0.03" y="0.03" z="0.365"/><translate x="0.55" y="0.35" z="0.365"/></transform><ref id="wood"/></shape>
    <!-- a 1.2 m tube of 4 cm diameter at 1.8 m along world x; rotating local z onto +x puts
         the cylinder's local +x, the luminaire's nadir, straight down -->
    <shape type="cylinder">
        <transform name="to_world"><scale x="0.02" y="0.02" z="1.2"/><rotate y="1" angle="90"/><translate x="-0.6" z="1.8"/></transform>
        <emitter type="photometric_cylinder">
            <float name="scale" value="$scale"/>
            <!-- L = flux / (pi A_side) = 2399.08 / (pi 0.15080) -->
            <float name="radiance" value="5064.11"/>
        </emitter>
    </shape>
</scene>
