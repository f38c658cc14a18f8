site_name: uvs, uncalibrated visual servoing
site_description: Spratling & Cipolla's uncalibrated visual servoing as an experiment tool
docs_dir: docs
site_dir: build/site
strict: true
exclude_docs: |
  reports/
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: [docs, .]
      check_paths: true
nav:
  - Home: index.md
  - Commands and bad input: commands.md
  - Experiment specs: specs.md
  - Settings and timings: settings.md
  - Logs and Foxglove: logs.md
  - Servo methods: servo.md
  - Contours: contours.md
  - Projective appearance: projective.md
  - Realistic scenes: scenes.md
  - Noise: noise.md
  - Arms: arms.md
  - Your own camera and robot: rigs.md
  - Textured targets: texture.md
  - Python API: api.md
  - Servoing in time: time.md
  - Movement fields: quiver.md
  - Benchmarks: benchmarks.md
  - Architecture: architecture.md
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
