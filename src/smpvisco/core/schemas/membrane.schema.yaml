$schema: "https://json-schema.org/draft/2020-12/schema"
# Referred to as membrane.schema.yaml#/$defs/membrane: a $ref to a file's root would be validated by a
# fresh validator (its $schema), which drops the defaults Snakemake's validate fills in.
# Lines are long on purpose: one key, its bounds, default and meaning on one line.
$ref: "#/$defs/membrane"
$defs:
  membrane:
    title: membrane section
    description: >-
      The finite-element membrane with a periodic array of holes (smpvisco.fe; config.yaml
      `membrane:`). The defaults below are the only place the package's membrane defaults are
      written: the option dataclasses (fe.mesh.CellGeometry, fe.stepping.SteppingOptions,
      fe.newton.SolverOptions, fe.buckling.BucklingOptions) take theirs from here, and the
      workflow fills them into its config from here.
    type: object
    additionalProperties: false
    required: [protocol]
    properties:
      geometry:
        title: geometry
        type: object
        default: {}
        additionalProperties: false
        description: the paper gives no dimensions; results are scale-free (no length scale in the model)
        properties:
          pitch: {type: number, exclusiveMinimum: 0, default: 1.0, description: hole spacing (mm)}
          radius_over_pitch: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 0.5, default: 0.4, description: "porosity pi r^2 / p^2 = 0.50"}
          porosity: {type: [number, "null"], exclusiveMinimum: 0, default: null, description: "if set, overrides radius_over_pitch"}
          thickness_over_pitch: {type: number, exclusiveMinimum: 0, default: 0.25}
          ellipticity: {type: number, minimum: 0, maximum: 0.5, default: 0.0014, description: "bottom-left hole: major axis 0.14 % longer (paper Sec. 4)"}
          ellipse_angle_deg: {type: number, default: 0.0, description: direction of that hole's major axis (0 = along x)}
      mesh: {$ref: "#/$defs/mesh", default: {}, description: "default: 16 x 8 x 4 = 512 hexahedra, one layer (paper)"}
      mesh_ci: {$ref: "#/$defs/mesh"}
      mesh_fine: {$ref: "#/$defs/mesh"}
      mesh_key: {type: string, enum: [mesh, mesh_ci, mesh_fine], default: mesh, description: which mesh the workflow runs}
      convergence:
        title: mesh convergence study
        type: object
        default: {}
        additionalProperties: false
        description: "`snakemake mesh_convergence` (opt-in, not in the default run): the protocol on each mesh, claim 8 per mesh (smpvisco.analysis.studies.mesh_convergence)"
        properties:
          meshes:
            type: object
            minProperties: 1
            propertyNames: {pattern: "^[A-Za-z][A-Za-z0-9_]*$", description: "a mesh name (letters, digits, _)"}
            additionalProperties: {$ref: "#/$defs/mesh"}
            description: "name: mesh settings; one-layer meshes that double n_theta and n_radial give the observed order; a mesh with more layers beside its one-layer twin the through-thickness effect"
            default:
              hex128: {n_theta: 4, n_radial: 2, layers: 1}
              hex512: {n_theta: 8, n_radial: 4, layers: 1}
              hex1024_2layers: {n_theta: 8, n_radial: 4, layers: 2}
              hex2048: {n_theta: 16, n_radial: 8, layers: 1}
              hex4096_2layers: {n_theta: 16, n_radial: 8, layers: 2}
              hex8192: {n_theta: 32, n_radial: 16, layers: 1}
          tolerance_C: {type: number, exclusiveMinimum: 0, default: 1.0, description: "a mesh is converged for claim 8 when its four temperatures lie this close to the finest mesh's"}
      in_plane:
        type: string
        enum: [fixed, free]
        default: fixed
        description: "fixed: u(X+L) = u(X) (laterally confined, hot press; paper); free: zero mean in-plane stress"
      protocol:
        $ref: "protocol.schema.yaml#/$defs/protocol"
        description: smpvisco.mechanics.protocols segments; strain = engineering strain of the thickness
      recovery_segment: {type: string, default: heat, description: heating segment of the recovery metric (claim 8)}
      material:
        title: material options
        type: object
        default: {}
        additionalProperties: false
        description: branch pruning (smpvisco.fe.assembly.constitutive_from_material)
        properties:
          prune: {type: boolean, default: true}
          k_frozen: {type: number, exclusiveMinimum: 0, default: 1.0e-9, description: "dt_r / (2 tau) below: branch elastic over the step"}
          k_relaxed: {type: number, exclusiveMinimum: 0, default: 1.0e+9, description: "above: branch fully relaxed"}
      stepping:
        title: stepping options
        type: object
        default: {}
        additionalProperties: false
        description: smpvisco.fe.stepping.SteppingOptions (adaptive steps of the membrane protocol)
        properties:
          max_strain_increment: {type: number, exclusiveMinimum: 0, default: 0.01}
          max_temperature_increment_C: {type: number, exclusiveMinimum: 0, default: 2.0}
          max_release_fraction: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.25}
          max_hold_fraction: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.1}
          first_step_fraction: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.5}
          grow: {type: number, minimum: 1, default: 1.5}
          cut: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.5}
          max_cutbacks: {type: integer, minimum: 0, default: 8}
          fast_iterations: {type: integer, minimum: 1, default: 4}
          predictor: {type: string, default: secant, description: "secant: extrapolate from the last two converged steps"}
      solver:
        title: solver options
        type: object
        default: {}
        additionalProperties: false
        description: smpvisco.fe.newton.SolverOptions
        properties:
          max_iterations: {type: integer, minimum: 1, default: 12}
          rtol: {type: number, exclusiveMinimum: 0, default: 1.0e-8}
          atol: {type: number, exclusiveMinimum: 0, default: 1.0e-11, description: times shear modulus times pitch^2}
          line_search: {type: boolean, default: false}
          max_halvings: {type: integer, minimum: 0, default: 8}
          divergence: {type: number, exclusiveMinimum: 1, default: 1.0e+4, description: residual growth over the best (after 4 iterations) that counts as failure}
          permc_spec: {type: string, enum: [NATURAL, MMD_ATA, MMD_AT_PLUS_A, COLAMD], default: MMD_AT_PLUS_A}
          symmetric_mode: {type: boolean, default: true}
          linear_solver: {type: string, enum: [superlu, pardiso], default: superlu, description: "pardiso needs requirements-pardiso.txt (SuperLU otherwise)"}
          threads: {type: integer, minimum: 1, default: 2, description: "threads sharing the material update over the Gauss points (bitwise the results of one); the Snakemake job declares them, and runs with fewer when it is given fewer cores"}
      buckling:
        title: buckling options
        type: object
        default: {}
        additionalProperties: false
        description: smpvisco.fe.buckling.BucklingOptions
        properties:
          monitor: {type: boolean, default: true}
          amplitude_over_pitch: {type: number, exclusiveMinimum: 0, default: 0.015}
          max_switches: {type: integer, minimum: 0, default: 4}
          antisymmetry_max: {type: number, minimum: 0, maximum: 1, default: 0.5, description: modes more antisymmetric through the thickness are spurious}
          n_modes: {type: integer, minimum: 1, default: 3}
      output:
        title: output options
        type: object
        additionalProperties: false
        properties:
          recovery_snapshots_C: {type: array, items: {type: number}, description: "Fig. 8 (plus the start and end of the heating)"}
          snapshot_every: {type: integer, minimum: 0}
          tile: {type: integer, minimum: 1, description: "Fig. 8: cells tiled tile x tile"}
      recovery_metric:
        title: recovery metric options
        type: object
        default: {}
        additionalProperties: false
        description: smpvisco.fe.holes.recovery_sequence
        properties:
          onset_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.05}
          complete_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.05}
          extremum_prominence: {type: number, exclusiveMinimum: 0, default: 0.02}
  mesh:
    title: mesh
    type: object
    additionalProperties: false
    properties:
      n_theta: {type: integer, minimum: 1, default: 8, description: elements along a quarter of a hole (one O-grid sector)}
      n_radial: {type: integer, minimum: 1, default: 4, description: elements across the ligament}
      layers: {type: integer, minimum: 1, default: 1, description: elements through the thickness}
      radial_growth: {type: number, exclusiveMinimum: 0, default: 1.0, description: size ratio of outermost to innermost radial element}
