# Table of contents: three parts. Part I follows the paper's argument; Part II holds the
# studies that go beyond it; Part III is the manual of the `squeal` command line.
format: jb-book
root: chapters/intro
parts:
  - caption: "Part I: The paper"
    # Numbered chapters give figures book-wide numbers (Figure 2.1), so {numref} across
    # chapters is unambiguous. Equations keep the paper's numbers (see README).
    numbered: true
    chapters:
      - file: chapters/at-a-glance
      - file: chapters/mechanics
      - file: chapters/probabilistic-criterion
      - file: chapters/simple-vs-complex
      - file: chapters/field-fit
      - file: chapters/reproduction
  - caption: "Part II: Beyond the paper"
    numbered: true
    chapters:
      - file: chapters/likelihood
      - file: chapters/nonlinear
      - file: chapters/speed-threshold
      - file: chapters/rail-humidity
      - file: chapters/network-statistics
  - caption: "Part III: Using squeal"
    numbered: true
    chapters:
      - file: chapters/user-guide
      - file: chapters/how-to-reproduce
  - caption: Appendix
    chapters:
      - file: chapters/standin
      - file: chapters/references
