% ---- execplain model facts ----
% action grasp_handle, object drawer_handle, entropy threshold 0.1
action(grasp_handle).
mode(default).
relation(in_front_of_x). value(in_front_of_x,false). value(in_front_of_x,true).
relation(in_front_of_y). value(in_front_of_y,false). value(in_front_of_y,true).
relation(behind_x). value(behind_x,false). value(behind_x,true).
relation(behind_y). value(behind_y,false). value(behind_y,true).
relation(above). value(above,false). value(above,true).
relation(below). value(below,false). value(below,true).
relation(centered_x). value(centered_x,false). value(centered_x,true).
relation(centered_y). value(centered_y,false). value(centered_y,true).
relation(centered_z). value(centered_z,false). value(centered_z,true).
% mode default: 6 preconditions from 12 successes of 50 experiences
learned(default).
pre(default,in_front_of_x,false).  % P=1.000 H=0.000 support=12/12
pre(default,in_front_of_y,false).  % P=1.000 H=0.000 support=12/12
pre(default,behind_x,false).  % P=1.000 H=0.000 support=12/12
pre(default,behind_y,false).  % P=1.000 H=0.000 support=12/12
pre(default,centered_x,true).  % P=1.000 H=0.000 support=12/12
pre(default,centered_z,true).  % P=1.000 H=0.000 support=12/12
axiom_group(1,at_most_one). axiom(1,in_front_of_x,true). axiom(1,behind_x,true).
axiom_group(2,at_most_one). axiom(2,in_front_of_y,true). axiom(2,behind_y,true).
axiom_group(3,at_most_one). axiom(3,above,true). axiom(3,below,true).

% ---- execplain checker encoding, version 1 ----
% Input: the model facts above (mode/1, learned/1, relation/1, value/2, pre/3, axiom_group/2,
% axiom/3) and, per candidate C, cand(C), in_mode(C,M) and one obs(C,R,V) per relation R.
% A candidate is accepted iff its mode was learned, its state is well formed, consistent with
% the domain axioms, and every precondition pre(M,R,V) of its mode is observed.
checker_version(1).
#defined cand/1. #defined obs/3. #defined in_mode/2. #defined pre/3. #defined learned/1.
#defined axiom_group/2. #defined axiom/3.

violated(C,R,V)  :- cand(C), in_mode(C,M), pre(M,R,V), not obs(C,R,V).
satisfied(C,R,V) :- cand(C), in_mode(C,M), pre(M,R,V), obs(C,R,V).
actual(C,R,W)    :- violated(C,R,_), obs(C,R,W).
unlearned(C,M)   :- cand(C), in_mode(C,M), not learned(M).

% well-formedness: one value per relation, one mode, only declared values
malformed(C) :- cand(C), relation(R), #count{ V : obs(C,R,V) } != 1.
malformed(C) :- cand(C), #count{ M : in_mode(C,M) } != 1.
malformed(C) :- obs(C,R,V), not value(R,V).

% domain axioms
inconsistent(C,G) :- cand(C), axiom_group(G,at_most_one),  #count{ R,V : axiom(G,R,V), obs(C,R,V) } > 1.
inconsistent(C,G) :- cand(C), axiom_group(G,at_least_one), #count{ R,V : axiom(G,R,V), obs(C,R,V) } < 1.

rejected(C) :- violated(C,_,_).
rejected(C) :- unlearned(C,_).
rejected(C) :- malformed(C).
rejected(C) :- inconsistent(C,_).
accepted(C) :- cand(C), not rejected(C).

#show accepted/1.
#show rejected/1.
#show violated/3.
#show satisfied/3.
#show actual/3.
#show unlearned/2.
#show malformed/1.
#show inconsistent/2.
#show obs/3.
#show in_mode/2.
