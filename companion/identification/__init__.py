"""Identification of the 2DOF vessel model from step experiments (Paper B Sec. 3, Appendix A).

experiment -> extraction -> fitting -> validation; ``companion identify`` (cli) runs them all.
"""
