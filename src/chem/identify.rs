//! Parameter identification (SPEC 2.4): a and d of the adsorption law from observed tip motion.
