site_name: passenger_ocp
site_description: Seat and suspension design around a 25-DOF biomechanical model of a vehicle passenger
repo_url: https://github.com/passenger-ocp/passenger_ocp
docs_dir: docs
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
nav:
  - Home: index.md
  - Guides:
      - The passenger model: model.md
      - Fidelity and identification: fidelity.md
      - Linear analysis: linear.md
      - Control design: control.md
      - Optimal-control design: ocp.md
      - Parameter studies: studies.md
      - Multi-start and Pareto fronts: design_studies.md
      - Speed profiles: ocp_speed.md
      - Command line: cli.md
  - API reference:
      - Foundation (ridecore): api/ridecore.md
      - Passenger model: api/model.md
      - Linear analysis and frequency responses: api/linear.md
      - Coupling: api/coupling.md
      - Control design: api/control.md
      - Comfort metrics: api/comfort.md
      - Fidelity (conditions, postural control, identification): api/fidelity.md
      - Optimal control: api/ocp.md
      - Studies: api/studies.md
      - Plots, animation and reports: api/plotting.md
      - Vehicle: api/vehicle.md
