site_name: taptraj
site_description: Mechanics, planning and control of tapping (impulsive manipulation)
docs_dir: docs
strict: true
nav:
  - Home: index.md
  - Problem files: problem-files.md
  - Sliding and single taps: mechanics.md
  - Planning: planning.md
  - The optimisation planner: nlp.md
  - Diagnosis: diagnosis.md
  - Diagnosis benchmark: diagnosis-benchmark.md
  - Experiments: experiments.md
  - Rerun: rerun.md
  - Benchmarks: benchmarks.md
  - Layout: layout.md
  - API reference: api.md
validation:
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
markdown_extensions:
  - tables
  - toc:
      permalink: true
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            show_source: false
            heading_level: 2
