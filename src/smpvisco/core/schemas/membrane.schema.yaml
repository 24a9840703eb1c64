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
        description: the unit cell; the paper gives no dimensions, and the results are scale-free (no length scale in the model)
        properties:
          pitch: {type: number, exclusiveMinimum: 0, default: 1.0, description: hole spacing (mm)}
          radius_over_pitch: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 0.5, default: 0.4, description: "hole radius / pitch (0.4: porosity pi r^2 / p^2 = 0.50)"}
          porosity: {type: [number, "null"], exclusiveMinimum: 0, default: null, description: "if set, overrides radius_over_pitch"}
          thickness_over_pitch: {type: number, exclusiveMinimum: 0, default: 0.25, description: "membrane thickness / pitch"}
          ellipticity: {type: number, minimum: 0, maximum: 0.5, default: 0.0014, description: "bottom-left hole: major axis 0.14 % longer (paper Sec. 4)"}
          ellipse_angle_deg: {type: number, default: 0.0, description: direction of that hole's major axis (0 = along x)}
      mesh: {$ref: "#/$defs/mesh", default: {}, description: "the default mesh (mesh_key: mesh): 16 x 8 x 4 = 512 hexahedra, one layer (paper)"}
      mesh_ci: {$ref: "#/$defs/mesh", description: "a small mesh for quick runs (mesh_key: mesh_ci)"}
      mesh_fine: {$ref: "#/$defs/mesh", description: "a finer mesh (mesh_key: mesh_fine)"}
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
            additionalProperties: {$ref: "#/$defs/mesh", description: "one mesh of the study"}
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
        description: the membrane protocol (docs/protocols.md); strain = engineering strain of the thickness
      recovery_segment: {type: string, default: heat, description: heating segment of the recovery metric (claim 8)}
      material:
        title: material options
        type: object
        default: {}
        additionalProperties: false
        description: branch pruning (smpvisco.fe.assembly.constitutive_from_material)
        properties:
          prune: {type: boolean, default: true, description: "treat branches beyond k_frozen and k_relaxed as elastic or relaxed (exact in those limits)"}
          k_frozen: {type: number, exclusiveMinimum: 0, default: 1.0e-9, description: "a branch whose dt_r / (2 tau) lies below this is elastic over the step"}
          k_relaxed: {type: number, exclusiveMinimum: 0, default: 1.0e+9, description: "a branch whose dt_r / (2 tau) lies above this is fully relaxed"}
      stepping:
        title: stepping options
        type: object
        default: {}
        additionalProperties: false
        description: adaptive steps of the membrane protocol (smpvisco.fe.stepping.SteppingOptions)
        properties:
          max_strain_increment: {type: number, exclusiveMinimum: 0, default: 0.01, description: "largest strain increment per step"}
          max_temperature_increment_C: {type: number, exclusiveMinimum: 0, default: 2.0, description: "largest temperature increment per step (degC)"}
          max_release_fraction: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.25, description: "largest fraction of a release segment per step"}
          max_hold_fraction: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.1, description: "largest fraction of a hold per step"}
          first_step_fraction: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.5, description: "first step of a segment, as a fraction of its largest step"}
          grow: {type: number, minimum: 1, default: 1.5, description: "step factor after a step that needed at most fast_iterations Newton iterations"}
          cut: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.5, description: "step factor after a failed step"}
          max_cutbacks: {type: integer, minimum: 0, default: 8, description: "consecutive cuts after which the run stops (FESolveError; the run so far is written)"}
          fast_iterations: {type: integer, minimum: 1, default: 4, description: "Newton iterations at most for a step to count as fast"}
          predictor: {type: string, default: secant, description: "secant: extrapolate from the last two converged steps"}
      solver:
        title: solver options
        type: object
        default: {}
        additionalProperties: false
        description: Newton iteration and linear solver of each step (smpvisco.fe.newton.SolverOptions)
        properties:
          max_iterations: {type: integer, minimum: 1, default: 12, description: "Newton iterations of a step before it counts as failed"}
          rtol: {type: number, exclusiveMinimum: 0, default: 1.0e-8, description: "Newton's tolerance on the residual relative to the first"}
          atol: {type: number, exclusiveMinimum: 0, default: 1.0e-11, description: "Newton's absolute residual tolerance, in units of shear modulus x pitch^2"}
          line_search: {type: boolean, default: false, description: "halve a Newton trial until the residual decreases (branch switching uses it regardless)"}
          max_halvings: {type: integer, minimum: 0, default: 8, description: "most halvings of one line search"}
          divergence: {type: number, exclusiveMinimum: 1, default: 1.0e+4, description: residual growth over the best (after 4 iterations) that counts as failure}
          permc_spec: {type: string, enum: [NATURAL, MMD_ATA, MMD_AT_PLUS_A, COLAMD], default: MMD_AT_PLUS_A, description: "column ordering of the SuperLU factorisation"}
          symmetric_mode: {type: boolean, default: true, description: "SuperLU's symmetric mode (diagonal pivots preferred)"}
          linear_solver: {type: string, enum: [superlu, pardiso], default: superlu, description: "pardiso needs requirements-pardiso.txt (SuperLU otherwise)"}
          threads: {type: integer, minimum: 1, default: 2, description: "threads sharing the material update over the Gauss points (bitwise the results of one); the Snakemake job declares them, and runs with fewer when it is given fewer cores"}
      buckling:
        title: buckling options
        type: object
        default: {}
        additionalProperties: false
        description: stability monitoring and branch switching (smpvisco.fe.buckling.BucklingOptions)
        properties:
          monitor: {type: boolean, default: true, description: "count negative eigenvalues after every step and switch to the buckled branch when one appears"}
          amplitude_over_pitch: {type: number, exclusiveMinimum: 0, default: 0.015, description: "scale of the amplitude steps along the critical mode, times the pitch"}
          max_switches: {type: integer, minimum: 0, default: 4, description: "most branch-switch attempts in a run"}
          antisymmetry_max: {type: number, minimum: 0, maximum: 1, default: 0.5, description: modes more antisymmetric through the thickness are spurious}
          n_modes: {type: integer, minimum: 1, default: 3, description: "lowest modes computed when a negative eigenvalue appears"}
      output:
        description: "snapshots and figure layout"
        title: output options
        type: object
        additionalProperties: false
        properties:
          recovery_snapshots_C: {type: array, items: {type: number}, description: "temperatures of the Fig. 8 snapshots during the heating (degC; its start and end are added)"}
          snapshot_every: {type: integer, minimum: 0, description: "a snapshot every this many steps besides the named ones (0: none)"}
          tile: {type: integer, minimum: 1, description: "Fig. 8: cells tiled tile x tile"}
      recovery_metric:
        title: recovery metric options
        type: object
        default: {}
        additionalProperties: false
        description: the recovery sequence of claim 8 from the hole shapes (smpvisco.fe.holes.recovery_sequence)
        properties:
          onset_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.05, description: "recovery onset: the hole aspect ratio has changed by this fraction of its largest change"}
          complete_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.05, description: "recovery complete: the aspect ratio is within this fraction of the way to the undeformed value"}
          extremum_prominence: {type: number, exclusiveMinimum: 0, default: 0.02, description: "a local minimum or maximum of the aspect ratio counts only if it changes by this much (absolute)"}
  mesh:
    description: "mesh of the unit cell: an O-grid of hexahedra around each hole"
    title: mesh
    type: object
    additionalProperties: false
    properties:
      n_theta: {type: integer, minimum: 1, default: 8, description: elements along a quarter of a hole (one O-grid sector)}
      n_radial: {type: integer, minimum: 1, default: 4, description: elements across the ligament}
      layers: {type: integer, minimum: 1, default: 1, description: elements through the thickness}
      radial_growth: {type: number, exclusiveMinimum: 0, default: 1.0, description: size ratio of outermost to innermost radial element}
