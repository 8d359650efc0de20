# A safe stop of the whole team, with its reason (coop's coop_Stop; "finished" at the end of a run; an operator's
# e-stop has the source operator:<name>). Mirrored on /coop/stop.
string<=32 source
uint32 cycle
string<=256 reason
