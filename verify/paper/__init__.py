"""The paper as printed, and its audit. transcription holds the equations of Roberts & Tayebi
(main text and appendix (73)-(91)) transcribed by hand in numpy, independent of derive/; rows
describes one audited equation; audit compares every row with AD of derive/'s chain over random
states and classifies it (ok, reading, erratum, inherited); lyapunov checks (48), (57), (64),
(66), (71) by AD; proofs proves the lemmas exactly with sympy; numpy_step composes the
transcription into a whole controller step (a peer of the benchmark); design_trajectory checks
Omega_d' (65) by AD against finite differences along a simulated design-model trajectory;
identities checks (57), the exact V2' of (66) and the step form of (65) on the chain as generated
(extensions on), for the extensions' tests."""
