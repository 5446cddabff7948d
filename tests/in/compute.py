# Golden input: a compute entry returning ivec2, int // and % with a negative divisor.
class CS(Attributes):
    gid: uvec3 = builtin.global_invocation_id

@compute(workgroup_size=(8, 8, 1))
def grid(c: CS) -> ivec2:
    x = int(c.gid.x) - 4
    return ivec2(x // 3, x % -3)
