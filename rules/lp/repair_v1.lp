% ---- execplain repair encoding, version 1 ----
% Input: the model facts, the checker's query candidate 0 (obs(0,R,V), in_mode(0,M)).
% A repair is a new qualitative state that satisfies every precondition of the mode and the
% domain axioms; it changes as few relations as possible (#minimize, enumerate with optN).
1 { new(R,V) : value(R,V) } 1 :- relation(R).
:- in_mode(0,M), pre(M,R,V), not new(R,V).
:- axiom_group(G,at_most_one),  #count{ R,V : axiom(G,R,V), new(R,V) } > 1.
:- axiom_group(G,at_least_one), #count{ R,V : axiom(G,R,V), new(R,V) } < 1.
changed(R,V) :- new(R,V), obs(0,R,W), V != W.
#minimize { 1,R : changed(R,_) }.
#show changed/2.
