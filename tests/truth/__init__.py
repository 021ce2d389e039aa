"""Independent truths for the blind diagnosis suite of `tubedem diagnose`.

Written from the paper (Leblicq et al. 2015) and from the conventions
docs/model.md records, never from tubedem's C source, so that a case made
here tests the diagnosis against physics it did not generate. One concern
a module:

  measurement  read and write measurement format 1
  joint        a joint's moment: Eqs. 2-14 and the truth's own joint effects
  contact      normal contact with denting in series (Eq. 17), plastic dent,
               Coulomb friction with stick-slip state
  chain        the planar quasi-static chain solved by equilibrium
  rig          what a rig and a machine do to a curve afterwards
  tubedem      running the `tubedem` program (bend, diagnose)
  cases        the suite's cases and their truth labels

See README.md beside this file.
"""
