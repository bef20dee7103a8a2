//! Recipe -> cooking functions with a language model: prompt rendering from named slots,
//! the backends (OpenAI-compatible, Anthropic, Gemini), the convert loop that validates
//! each reply and feeds the errors back, and the on-disk response cache.
