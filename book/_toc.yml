# Table of contents. Notebooks live in ../notebooks (book/notebooks is a symlink);
# tools/run_study.py executes them in the order listed here.
format: jb-book
root: intro
parts:
  - caption: The study
    numbered: true  # chapter numbers = notebook numbers; figures are numbered per chapter (Fig. 5.3)
    chapters:
      - file: notebooks/01_conventional_do
      - file: notebooks/02_framework
      - file: notebooks/03_allpass_inverse
      - file: notebooks/04_compensator_metric
      - file: notebooks/05_hdd_application
      - file: notebooks/06_complete_solutions
      - file: notebooks/07_sampled_servo
      - file: notebooks/08_nss_benchmark
      - file: notebooks/09_improved_do
      - file: notebooks/10_hdd_fronts
      - file: claims
  - caption: Appendix
    chapters:
      - file: notebooks/00_pipeline_check
      - file: references
