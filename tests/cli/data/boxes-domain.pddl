(define (domain boxes)
  (:requirements :strips :typing :numeric-fluents :action-costs)
  (:types box place)
  (:predicates (at ?b - box ?p - place) (free ?p - place))
  (:functions (total-cost) (weight ?b - box))
  (:action move
    :parameters (?b - box ?from ?to - place)
    :precondition (and (at ?b ?from) (free ?to))
    :effect (and (at ?b ?to) (not (at ?b ?from)) (free ?from) (not (free ?to)) (increase (total-cost) (weight ?b)))))
