# Table of contents: add each chapter here as it lands.
format: jb-book
root: book/intro
parts:
  - caption: Using this book
    chapters:
      - file: chapters/00_glance
      - file: chapters/00_reproduced
      - file: book/running
  - caption: Data
    chapters:
      - file: chapters/01_data
  - caption: Grip classification (thesis chapters 2 and 3)
    chapters:
      - file: chapters/02_cnn
      - file: chapters/03_sift_vs_cnn
      - file: chapters/04_transfer
      - file: chapters/05_realtime
  - caption: Grasp detection (thesis chapter 4)
    chapters:
      - file: chapters/06_beliefmaps
      - file: chapters/07_fcrn
  - caption: Depth, grasp maps and the grip (thesis chapter 5)
    chapters:
      - file: chapters/08_fusion
  - caption: Back matter
    chapters:
      - file: chapters/09_full_profile
      - file: book/bibliography
