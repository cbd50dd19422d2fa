// lbl-cloud's flags and scene-file settings, defined once: the tool (lbl_cloud.cpp) and the
// scene-file fuzzer (tests/fuzz) parse with the same app.
#include "cloud_options.hpp"

#include "tool.hpp"

namespace lbl::cloud {

void add_options(CLI::App& app, Options& o) {
    app.set_config("--scene", "", "Scene file (TOML): the same settings as the flags, e.g. sigma-s = 0.9");
    app.allow_config_extras(false);
    app.config_formatter(std::make_shared<lbl::tool::SceneFileFormat>());
    auto* volume = app.add_option_group("volume");
    auto* input = volume
                      ->add_option("--input", o.volume.input,
                                   "Density volume, .vdb (float or double grid) or .vol; none: generate one")
                      ->check(CLI::ExistingFile);
    // Settings of the input file: without one they would be ignored without a word.
    volume->add_option("--grid", o.volume.grid, "VDB grid to read (default: 'density', else the first scalar grid)")
        ->needs(input);
    volume->add_option("--up", o.volume.up, "The input volume's up axis: z, or y (turned to z)")
        ->check(CLI::IsMember({"y", "z"}))
        ->needs(input)
        ->capture_default_str();
    volume
        ->add_flag("--normalize", o.volume.normalize,
                   "Divide densities by their maximum (else values above 1 are refused)")
        ->needs(input);
    volume->add_option("--size", o.volume.size, "Lattice sites along the longest edge")->capture_default_str();
    // A negative seed would wrap to 2^64 - 1 without a word.
    volume->add_option("--seed", o.volume.seed, "Seed of the generated cloud")
        ->check(CLI::Validator(
            [](std::string& v) {
                return v.find('-') == std::string::npos ? std::string() : "a seed is a whole number >= 0, not " + v;
            },
            "SEED >= 0"))
        ->capture_default_str();
    volume->add_option("--voxel-size", o.voxel_size, "World length of one site")->capture_default_str();
    auto* medium = app.add_option_group("medium and light");
    medium
        ->add_option("--model", o.model,
                     "physical (per unit length, true absorption: a cloud as it is in nature) or seed (the "
                     "paper's model: per-step coefficients)")
        ->check(CLI::IsMember({"seed", "physical"}))
        ->capture_default_str();
    medium
        ->add_option("--lattice", o.lattice,
                     "Lattice: d3q19, or d3q27 (physical model only: a few percent more accurate for "
                     "forward scattering, 1.4-1.8x the time and memory)")
        ->check(CLI::IsMember({"d3q19", "d3q27"}))
        ->capture_default_str();
    medium->add_option("--sigma-s", o.sigma_s,
                       "Scattering at density 1: per unit length (physical, default 0.999), per step (seed, "
                       "default 0.9)");
    medium->add_option("--sigma-a", o.sigma_a,
                       "Absorption at density 1: per unit length (physical, default 0.001), per step (seed, "
                       "default 0.1)");
    medium->add_option("--g", o.g, "Henyey-Greenstein asymmetry (implies --phase hg); 0 is isotropic")
        ->capture_default_str();
    medium
        ->add_option("--phase", o.phase,
                     "Phase function: cloud (water droplets of --droplet-diameter; the physical model's "
                     "default) or hg (Henyey-Greenstein of --g; the seed's)")
        ->check(CLI::IsMember({"hg", "cloud"}));
    medium->add_option("--droplet-diameter", o.droplet_diameter,
                       "Cloud droplet diameter in micrometres, 5 to 50 (default 20); the cloud phase only");
    medium
        ->add_option("--truncation", o.truncation,
                     "Forward peak on the physical model's lattice: delta-m (moved into the unscattered beam, "
                     "single scattering exact; the default) or none; the physical model only")
        ->check(CLI::IsMember({"delta-m", "none"}));
    medium->add_option("--sun", o.sun, "Direction the sunlight travels, x,y,z (z up)")
        ->expected(3)
        ->delimiter(',')
        ->capture_default_str();
    medium->add_option("--sun-intensity", o.sun_intensity, "Sun irradiance")->capture_default_str();
    medium->add_option("--sky", o.sky, "Isotropic sky radiance entering the lattice")->capture_default_str();
    auto* solver = app.add_option_group("solver");
    solver
        ->add_option("--solver", o.solver,
                     "How the lighting reaches steady state: step (time stepping, every backend), sweep (transport "
                     "sweeps with a coarse balance, the CPU's with float storage; the same fixed point), or auto "
                     "(sweep where it runs and its memory fits, else step)")
        ->check(CLI::IsMember({"auto", "step", "sweep"}))
        ->capture_default_str();
    solver
        ->add_option("--tolerance", o.tolerance,
                     "Stop when the relative L1 change per step (per sweep, where sweeps solve) is below this")
        ->capture_default_str();
    solver->add_option("--max-steps", o.max_steps, "Step limit of time stepping")->capture_default_str();
    solver->add_option("--max-sweeps", o.max_sweeps, "Sweep limit of the sweeps")->capture_default_str();
    solver
        ->add_option("--coarse-cells", o.coarse_cells,
                     "Edge in sites of the cells whose light balance accelerates the sweeps (0: none), or auto: 8, "
                     "or 4 where 8 sites of the densest medium span more than 3 diffusion lengths")
        ->check(CLI::Validator(
            [](const std::string& text) -> std::string {
                if (text == "auto") return {};
                std::size_t used = 0;
                int n = -1;
                try {
                    n = std::stoi(text, &used);
                } catch (const std::exception&) {
                }
                return used == text.size() && n >= 0 && n <= 1024 ? std::string{}
                                                                  : "expected auto or a whole number 0 to 1024";
            },
            "auto|N"))
        ->capture_default_str();
    solver->add_option("--backend", o.backend, "cpu or gl")->check(CLI::IsMember({"cpu", "gl"}))->capture_default_str();
    solver->add_option("--gl", o.gl_platform, "GL platform for --backend gl")
        ->check(CLI::IsMember({"osmesa", "egl"}))
        ->capture_default_str();
    solver
        ->add_option("--storage", o.storage,
                     "What the scattered light's populations are stored in: float, or half (2 bytes, computed in "
                     "float; the physical model on the CPU)")
        ->check(CLI::IsMember({"float", "half"}))
        ->capture_default_str();
    solver->add_option("--threads", o.threads, "CPU threads (0: OpenMP's default)")->capture_default_str();
    solver->add_option("--progress", o.progress, "Progress bar on stderr: auto (when a terminal), on, off")
        ->check(CLI::IsMember({"auto", "on", "off"}))
        ->capture_default_str();
    auto* image = app.add_option_group("camera and image");
    image->add_option("--camera", o.camera, "Camera position x,y,z (default: in front of the volume)")
        ->expected(3)
        ->delimiter(',');
    image->add_option("--target", o.target, "Point the camera looks at (default: the volume's centre)")
        ->expected(3)
        ->delimiter(',');
    image
        ->add_option("--camera-up", o.camera_up,
                     "Camera up vector x,y,z (default: z, or y when the camera looks straight down or up)")
        ->expected(3)
        ->delimiter(',');
    image->add_option("--fov", o.image.fov, "Vertical field of view, degrees")->capture_default_str();
    image->add_option("--width", o.image.width, "Image width")->capture_default_str();
    image->add_option("--height", o.image.height, "Image height")->capture_default_str();
    image
        ->add_option("--light", o.image.light,
                     "In-scattered light: lattice (the lattice alone) or single+multiple (exact single scattering "
                     "of the sun plus the lattice's scattered light)")
        ->check(CLI::IsMember({"lattice", "single+multiple"}))
        ->capture_default_str();
    image->add_option("--exposure", o.image.exposure, "Exposure before tone mapping")->capture_default_str();
    image->add_option("--march-step", o.image.march_step, "Ray-march step, in sites")->capture_default_str();
    auto* output = app.add_option_group("output");
    output
        ->add_option("--output", o.image.output,
                     "Tone-mapped PNG, a name ending in .png (empty: none); folders are created. A failed run "
                     "writes none of its files and leaves earlier ones as they were")
        ->capture_default_str();
    output->add_option("--pfm", o.image.pfm, "Linear radiance image, PFM (a name ending in .pfm)");
    output->add_option(
        "--vdb", o.vdb,
        "Light field as OpenVDB float grids (a name ending in .vdb): density, light, light_scattered and, for an "
        "anisotropic lattice phase, light_scattered_flux_x/y/z (its net flux F: a renderer "
        "scatters it towards w as (light_scattered + 3 g F.w) / (4 pi), g the lattice's)");
    output->add_option("--history", o.history,
                       "The lighting's residual history as CSV (a name ending in .csv): iteration (the step count at "
                       "each residual check, or the sweep where sweeps solve), residual (per step, or per sweep), "
                       "seconds since the iterations began");
}

}  // namespace lbl::cloud
