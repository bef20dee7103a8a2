(define (domain fuel)
  (:requirements :strips :numeric-fluents)
  (:predicates (at ?x)))
