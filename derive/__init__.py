"""vtolgen.derive — the symbolic model (CasADi SX), the single source of truth.

config (TOML) -> params (derived constants) -> chain (the paper's equations, SX)
-> spec (which functions are generated) -> codegen (C emitter) -> generated/.
"""
